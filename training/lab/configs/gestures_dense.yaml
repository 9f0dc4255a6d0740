# Curriculum stage 6 (after mixed_gestures.yaml; warm-start with --init from it): the same mixed
# terrain and suite-like paths, but a gesture in every plan and plans of 8 s, so that about half
# of all frames carry content (mixed_gestures: ~10 %); episodes of 3 s so that the random starts
# spread over the whole plan. The standard suite's gesture cases (4 of 9) fell within 1.5-3 s of
# the gesture's onset with every earlier policy.
#   pacer-plus train --config training/lab/configs/gestures_dense.yaml --out runs/gestures_dense \
#       --init runs/mixed_gestures
base: cpu
env:
  pool_plans: 128
  pool_seconds: 8.0
  pool_content_prob: 1.0
  assist: 0.0
  sampler:
    speed_range: [0.4, 1.6]
    stop_rate: 0.0
  termination:
    max_joint_error: 0.5
    episode_steps: 90
ppo:
  assist_decay: 0.0
  kl_target: 0.01
  lr: 2.0e-5
eval_every: 50
