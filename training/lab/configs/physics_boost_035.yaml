# One step down the assist under the boost (idea V): physics_boost.yaml's recipe at scale 0.35
# instead of 0.40, warm-started from its run (networks and critic):
#   pacer-plus train --config training/lab/configs/physics_boost_035.yaml --out runs/pa6 --init runs/pa5
base: physics_boost.yaml
env:
  assist: 0.35
