# Idea Z: the boost recipe (physics_boost.yaml) on pool plans whose turns are capped the way the
# runtime's would be (planner max_yaw_rate 2.0 rad/s), with three times the sharp turns
# (physics_boost_turns.yaml's rate), so that the policy learns the capped references a capped runtime
# would give it. Warm start from the shipped file:
#   pacer-plus train --config training/lab/configs/physics_boost_capped.yaml --out runs/pa10 \
#       --init pacer_plus_core/policy/data/pedestrian.safetensors
base: physics_boost_turns.yaml
env:
  pool_planner:
    max_yaw_rate: 2.0
