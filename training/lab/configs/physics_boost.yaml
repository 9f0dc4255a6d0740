# The physics pedestrian of physics_upright.yaml trained under the assist it now ships with: the
# boost near a fall (env.assist_boost 1.0 from pelvis up-axis z 0.9 / 0.1 m below the reference,
# control.boosted_scale), the whole wrench still penalised (reward.assist_coef), so that a policy
# that gets near a fall pays for the boost and learns to stay out of its range. Warm start from the
# shipped file:
#   pacer-plus train --config training/lab/configs/physics_boost.yaml --out runs/pa5 \
#       --init pacer_plus_core/policy/data/pedestrian.safetensors
base: ../../configs/physics_upright.yaml
env:
  assist_boost: 1.0
  assist_boost_tilt: 0.9
  assist_boost_sink: 0.1
