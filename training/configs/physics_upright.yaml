# The physics pedestrian under the gated assist with an upright drive: the pelvis wrench of
# physics_assist.yaml plus a roll/pitch torque toward the world vertical (env.assist_kp_up …), held
# at scale 0.4 with the whole wrench penalised (reward.assist_coef). Warm start from pa2:
#   pacer-plus train --config training/configs/physics_upright.yaml --out runs/pa3 --init runs/pa2
base: cpu
env:
  pool_plans: 96
  pool_seconds: 12.0
  pool_content_prob: 1.0
  assist: 0.4
  assist_kp_up: 1200.0
  assist_kd_up: 120.0
  assist_max_up_torque: 750.0
  sampler:
    speed_range: [0.4, 1.6]
    stop_rate: 0.0
  reward:
    assist_coef: 0.5
  termination:
    max_joint_error: 0.5
    episode_steps: 150
ppo:
  assist_decay: 0.0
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
