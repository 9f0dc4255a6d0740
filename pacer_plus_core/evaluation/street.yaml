# What a street pedestrian does besides walking on: single corners, stopping, standing. Flat
# ground, the whole body tracked. corner_A_S: 4 m straight, one corner of A = 45 / 90 / 135 / 180
# degrees, 4 m straight at S = 0.6 / 1.0 / 1.4 m/s, then 2 s standing; stop_S: 4 m straight, then
# standing for 5-6 s (waiting at a kerb); stand: 8 s standing. training/lab/LOG.md, 2026-12-18.
#   pacer-plus eval --suite street --policy POLICY
cases:
  - {name: corner_45_0p6, terrain: flat, waypoints: [[-4, 0], [0, 0], [2.828, 2.828]], speed: 0.6, part: whole, duration: 16}
  - {name: corner_90_0p6, terrain: flat, waypoints: [[-4, 0], [0, 0], [0, 4]], speed: 0.6, part: whole, duration: 16}
  - {name: corner_135_0p6, terrain: flat, waypoints: [[-4, 0], [0, 0], [-2.828, 2.828]], speed: 0.6, part: whole, duration: 16}
  - {name: corner_180_0p6, terrain: flat, waypoints: [[-4, 0], [0, 0], [-4, 0]], speed: 0.6, part: whole, duration: 16}
  - {name: corner_45_1p0, terrain: flat, waypoints: [[-4, 0], [0, 0], [2.828, 2.828]], speed: 1.0, part: whole, duration: 10}
  - {name: corner_90_1p0, terrain: flat, waypoints: [[-4, 0], [0, 0], [0, 4]], speed: 1.0, part: whole, duration: 10}
  - {name: corner_135_1p0, terrain: flat, waypoints: [[-4, 0], [0, 0], [-2.828, 2.828]], speed: 1.0, part: whole, duration: 10}
  - {name: corner_180_1p0, terrain: flat, waypoints: [[-4, 0], [0, 0], [-4, 0]], speed: 1.0, part: whole, duration: 10}
  - {name: corner_45_1p4, terrain: flat, waypoints: [[-4, 0], [0, 0], [2.828, 2.828]], speed: 1.4, part: whole, duration: 8}
  - {name: corner_90_1p4, terrain: flat, waypoints: [[-4, 0], [0, 0], [0, 4]], speed: 1.4, part: whole, duration: 8}
  - {name: corner_135_1p4, terrain: flat, waypoints: [[-4, 0], [0, 0], [-2.828, 2.828]], speed: 1.4, part: whole, duration: 8}
  - {name: corner_180_1p4, terrain: flat, waypoints: [[-4, 0], [0, 0], [-4, 0]], speed: 1.4, part: whole, duration: 8}
  - {name: stop_0p6, terrain: flat, waypoints: [[-4, 0], [0, 0]], speed: 0.6, part: whole, duration: 12}
  - {name: stop_1p0, terrain: flat, waypoints: [[-4, 0], [0, 0]], speed: 1.0, part: whole, duration: 10}
  - {name: stop_1p4, terrain: flat, waypoints: [[-4, 0], [0, 0]], speed: 1.4, part: whole, duration: 8}
  - {name: stand, terrain: flat, waypoints: [[0, 0]], speed: 1.0, part: whole, duration: 8}
