# Runtime fall check (training/lab/LOG.md, 2026-12-15): pacer-plus run THIS_FILE --policy P --out DIR --no-progress --json; read "falls".
name: curve
duration: 12
seed: 0
terrain: {kind: flat, seed: 0}
camera: {mode: follow, target: walker}
pedestrians:
  - id: walker
    body: {height: 1.75, mass: 70, sex: male}
    path: [[-6, -4], [-2, -1], [2, -1], [5, 2], [5, 6]]
    speed: 1.1
    mode: physics
