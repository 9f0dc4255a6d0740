# A pedestrian crosses the road and steps up the curb onto the sidewalk; another walks along it.
name: crossing
duration: 14
seed: 0
terrain: {kind: curb, seed: 0}
camera: {mode: follow, target: crosser}
pedestrians:
  - id: crosser
    body: {height: 1.78, mass: 75, sex: male}
    path: [[-2, -6], [-1, -1], [0, 1.5], [4, 3]]
    speed: 1.3
    mode: physics
  - id: stroller
    body: {height: 1.62, mass: 58, sex: female}
    path: [[-7, 2.5], [7, 2.5]]
    speed: 1.0
    content: talking on the phone
    mode: physics
