# Idea W: the boost recipe (physics_boost.yaml) on the runtime's paths (physics_repath.yaml's pool:
# half of the plans re-path part-way, the runtime sampler's speeds and stops), so that the policy
# pays for the boost where the long runs need it. Warm start from the shipped file:
#   pacer-plus train --config training/lab/configs/physics_boost_repath.yaml --out runs/pa7 \
#       --init pacer_plus_core/policy/data/pedestrian.safetensors
base: physics_boost.yaml
env:
  pool_repath: 0.5
  sampler:
    speed_range: [0.5, 1.8]
    stop_rate: 0.02
