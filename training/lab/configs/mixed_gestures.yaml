# Curriculum stage 5 (after gestures_flat.yaml; warm-start with --init runs/gestures_flat): the cpu
# task's mixed terrain (slopes, stairs, curbs, rough ground, obstacles) with gestures in half the
# plans, on the suite-like paths (no stops, the sampler's heading noise and sharp turns,
# 0.4-1.6 m/s), 64 plans, tracked-joint stop 0.5 m, cpu mask mix, no assist, small PPO steps.
#   pacer-plus train --config training/lab/configs/mixed_gestures.yaml --out runs/mixed_gestures \
#       --init runs/gestures_flat
base: cpu
env:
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
