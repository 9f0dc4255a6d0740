# The learning check's task as a resumable, many-hour run: flat ground, whole body tracked, no
# virtual assistant, no tracked-joint termination (falls and the 0.5 m trajectory bound end an
# episode). The question it answers (training/lab/LOG.md, 2026-12-14): does unassisted walking appear
# at 1e7-5e7 samples with the plain PPO set-up? Start with
#   pacer-plus train --config training/lab/configs/balance_first.yaml --out runs/balance_first
# and continue with --resume; warm-start the full task from it with --init.
base: cpu
env:
  terrain: flat
  pool_plans: 32
  assist: 0.0
  termination:
    max_joint_error: 10.0
    episode_steps: 300
  masks:
    probs: [[whole, 1.0]]
ppo:
  assist_decay: 0.0
eval_every: 100
