# The shipped physics pedestrian: the gm15a recipe trained under the gated assist's pelvis wrench,
# with the wrench penalised (reward.assist_coef) and the assist lowered while falls stay rarer than
# one per assist_target_steps steps. Warm start from the committed unassisted lineage:
#   pacer-plus train --config training/configs/physics_assist.yaml --out runs/pa1 \
#       --init training/runs/gm15a/policy.safetensors
base: cpu
env:
  pool_plans: 96
  pool_seconds: 12.0
  pool_content_prob: 1.0
  assist: 0.6
  sampler:
    speed_range: [0.4, 1.6]
    stop_rate: 0.0
  reward:
    assist_coef: 0.5
  termination:
    max_joint_error: 0.5
    episode_steps: 150
ppo:
  assist_decay: 0.003
  assist_target_steps: 600
  assist_floor: 0.05
  kl_target: 0.01
  lr: 2.0e-5
  horizon: 128
  minibatch: 4096
  ema_decay: 0.992
  sym_coef: 10.0
  critic_warmup: 50
eval_every: 50
