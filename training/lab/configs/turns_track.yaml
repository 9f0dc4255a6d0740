# Curriculum stage 3 (after straight_track.yaml; warm-start with --init runs/straight_track): the
# sampler's full paths on flat ground (turns, sharp turns, speed changes and stops, 0.5-1.8 m/s, the
# standard suite's speed range), 64 plans, still no gestures; tracked-joint termination 0.5 m and the
# cpu mask mix as in stage 2.
#   pacer-plus train --config training/lab/configs/turns_track.yaml --out runs/turns_track \
#       --init runs/straight_track
base: cpu
env:
  terrain: flat
  terrain_size: 40.0
  pool_plans: 64
  pool_content_prob: 0.0
  assist: 0.0
  termination:
    max_joint_error: 0.5
    episode_steps: 300
ppo:
  assist_decay: 0.0
eval_every: 50
