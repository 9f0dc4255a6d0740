# Runtime fall check (training/lab/LOG.md, 2026-12-15): pacer-plus run THIS_FILE --policy P --out DIR --no-progress --json; read "falls".
name: curb_wave
duration: 10
seed: 0
terrain: {kind: curb, seed: 0}
camera: {mode: follow, target: waver}
pedestrians:
  - id: waver
    body: {height: 1.75, mass: 70, sex: male}
    path: [[-2, -6], [-1, -1], [0, 1.5], [4, 3]]
    speed: 1.1
    content: wave_right
    mode: physics
