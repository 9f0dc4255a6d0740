# the 2026-12-17 assisted fine-tuning (run gm11a, training/lab/LOG.md): gestures_mixed.yaml with a fixed
# virtual assistant (0.4: a pelvis PD wrench toward the reference, at most 280 N), 8 k-sample PPO
# updates and a weight average. Start from the committed policy (2026-12-17 started from
# gestures_mixed's file, removed from the repo in 2026-12-18); a warm start keeps the assist a
# config names (it takes the source's only when neither the YAML nor --set names env.assist).
#   pacer-plus train --config training/lab/configs/gestures_assist.yaml --out runs/gm11a \
#       --init training/runs/gm15a/policy.safetensors
base: cpu
env:
  pool_plans: 96
  pool_seconds: 12.0
  pool_content_prob: 1.0
  assist: 0.4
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
  horizon: 128
  minibatch: 4096
  ema_decay: 0.992
  critic_warmup: 50
eval_every: 50
