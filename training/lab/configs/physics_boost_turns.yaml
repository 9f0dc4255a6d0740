# The boost recipe (physics_boost.yaml, scale 0.40) on pool paths with three times the sharp turns
# (idea Y): the runtime's long runs fall at the reference's sharp pivots, and a 12 s pool plan met
# 0.6 of them on average. Warm start from the shipped file:
#   pacer-plus train --config training/lab/configs/physics_boost_turns.yaml --out runs/pa9 \
#       --init pacer_plus_core/policy/data/pedestrian.safetensors
base: physics_boost.yaml
env:
  sampler:
    sharp_turn_rate: 0.15
