# Someone walks along the kerb, stops facing the road and waves at an approaching car, then walks on.
name: wave_at_car
duration: 16
seed: 2
terrain: {kind: curb, seed: 0}
camera: {mode: follow, target: waver}
pedestrians:
  - id: waver
    body: {height: 1.70, mass: 65, sex: female}
    path: [[-6, 1.2], [0, 1.2], [0, 1.2], [5, 1.5]]
    times: [0, 5, 10, 14]
    content: wave with the right hand
    content_start: 5.5
    parts: right_arm
    mode: physics
