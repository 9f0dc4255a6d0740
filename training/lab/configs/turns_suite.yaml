# Curriculum stage 3b (after turns_track.yaml; warm-start with --init runs/turns_kl): flat-ground paths
# drawn like the standard suite's seeded cases (heading noise and sharp turns as the sampler's
# defaults, no stops), speeds 0.4-1.6 m/s (the suite's 0.7-1.3 m/s cases draw within +-0.3 m/s),
# 64 plans, no gestures, tracked-joint stop 0.5 m, cpu mask mix; small PPO steps (adaptive
# learning rate on a KL of 0.01, from 2e-5), which did no worse than the default large steps on
# turns (training/lab/LOG.md, 2026-12-15).
#   pacer-plus train --config training/lab/configs/turns_suite.yaml --out runs/turns_suite \
#       --init runs/turns_kl
base: cpu
env:
  terrain: flat
  terrain_size: 40.0
  pool_plans: 64
  pool_content_prob: 0.0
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
