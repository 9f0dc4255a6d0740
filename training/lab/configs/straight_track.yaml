# Curriculum stage 2 (after straight_first.yaml; warm-start with --init runs/straight_first): the
# same straight walks, now with the tracked-joint termination (0.5 m) and the cpu mix of tracking
# masks (none, upper body, arms, one arm, head, whole body, random subsets). Stage 1 tracked the
# whole body only, and a policy that always sees the whole-body goal falls when the runtime gives it
# none (a pedestrian without content): 150 -> 50.5 of 150 steps (training/lab/LOG.md, 2026-12-15).
#   pacer-plus train --config training/lab/configs/straight_track.yaml --out runs/straight_track \
#       --init runs/straight_first
base: cpu
env:
  terrain: flat
  terrain_size: 40.0
  pool_plans: 32
  pool_content_prob: 0.0
  assist: 0.0
  sampler:
    speed_range: [1.0, 1.4]
    heading_noise: 0.0
    sharp_turn_rate: 0.0
    speed_change_rate: 0.0
    stop_rate: 0.0
  termination:
    max_joint_error: 0.5
    episode_steps: 300
ppo:
  assist_decay: 0.0
eval_every: 50
