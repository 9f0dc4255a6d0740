# Curriculum stage 7 (after gestures_dense.yaml; warm-start with --init from it): one pool between
# mixed_gestures (content in ~10 % of frames, 20 s plans) and gestures_dense (45 %, 8 s plans):
# a gesture in every 12 s plan (~33 % of frames), 5 s episodes, the same mixed terrain and paths.
# gestures_dense raised the gesture cases and lowered the walks (training/lab/LOG.md, 2026-12-15).
#   pacer-plus train --config training/lab/configs/gestures_mixed.yaml --out runs/gestures_mixed \
#       --init runs/gestures_dense
base: cpu
env:
  pool_plans: 96
  pool_seconds: 12.0
  pool_content_prob: 1.0
  assist: 0.0
  sampler:
    speed_range: [0.4, 1.6]
    stop_rate: 0.0
  termination:
    max_joint_error: 0.5
    episode_steps: 150
ppo:
  assist_decay: 0.0
  kl_target: 0.01
  lr: 2.0e-5
eval_every: 50
