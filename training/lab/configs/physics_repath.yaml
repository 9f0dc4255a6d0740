# The physics pedestrian of physics_upright.yaml trained on the runtime's paths: half of the pool's
# plans switch to a new path part-way (at the first path's end or mid-walk, the new plan blended in
# from the old one, as runtime.Simulation re-paths a pedestrian) and end standing, and the paths are
# drawn with the runtime sampler's speeds and stops. Warm start from pa3:
#   pacer-plus train --config training/lab/configs/physics_repath.yaml --out runs/pa4 --init runs/pa3
base: ../../configs/physics_upright.yaml
env:
  pool_repath: 0.5
  sampler:
    speed_range: [0.5, 1.8]
    stop_rate: 0.02
