# Curriculum stage 1: the learning check's task (straight walks, flat ground, whole body tracked,
# no virtual assistant, no tracked-joint termination) as a resumable trainer run with more than one
# walk: 32 straight paths at 1.0-1.4 m/s, no gestures. On the 120 Hz plant the single-walk check
# climbs past 70 of 90 steps within 2 M samples (training/lab/LOG.md, 2026-12-15). Then warm-start
# balance_first.yaml (turns, 0.5-1.8 m/s) from it with --init, and the full task after that.
#   pacer-plus train --config training/lab/configs/straight_first.yaml --out runs/straight_first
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
    max_joint_error: 10.0
    episode_steps: 300
  masks:
    probs: [[whole, 1.0]]
ppo:
  assist_decay: 0.0
eval_every: 50
