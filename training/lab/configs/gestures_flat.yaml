# Curriculum stage 4 (after turns_track.yaml with small steps; warm-start with --init runs/turns_kl):
# the suite-like flat-ground paths of turns_suite.yaml (no stops, the sampler's heading noise and
# sharp turns, 0.4-1.6 m/s), now with a gesture composited into half the plans (the cpu task's
# share: waves, phone calls, pointing from the library), 64 plans, tracked-joint stop 0.5 m, cpu
# mask mix, small PPO steps.
#   pacer-plus train --config training/lab/configs/gestures_flat.yaml --out runs/gestures_flat \
#       --init runs/turns_kl
base: cpu
env:
  terrain: flat
  terrain_size: 40.0
  pool_plans: 64
  pool_content_prob: 0.5
  assist: 0.0
  sampler:
    speed_range: [0.4, 1.6]
    stop_rate: 0.0
  termination:
    max_joint_error: 0.5
    episode_steps: 300
ppo:
  assist_decay: 0.0
  kl_target: 0.01
  lr: 2.0e-5
eval_every: 50
