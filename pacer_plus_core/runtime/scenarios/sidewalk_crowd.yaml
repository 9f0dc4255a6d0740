# Eight people on a sidewalk, both directions, at different speeds, some with gestures.
name: sidewalk_crowd
duration: 15
seed: 1
terrain: {kind: curb, seed: 0}
camera: {mode: fixed, lookat: [0, 3, 0.8], distance: 14, azimuth: 110, elevation: -30}
pedestrians:
  - {id: p0, path: [[-8, 1.5], [8, 1.5]], speed: 1.4}
  - {id: p1, path: [[8, 2.5], [-8, 2.5]], speed: 1.1, content: texting, parts: [L_Shoulder, L_Elbow, L_Wrist, L_Hand, R_Shoulder, R_Elbow, R_Wrist, R_Hand]}
  - {id: p2, path: [[-6, 3.5], [8, 3.0]], speed: 0.8, body: {height: 1.55, mass: 52, sex: female}}
  - {id: p3, path: [[7, 4.0], [-8, 4.0]], speed: 1.6}
  - {id: p4, path: [[-8, 2.0], [0, 2.2], [8, 2.0]], speed: [1.2, 0.9], content: look_around, start: 2.0}
  - {id: p5, path: [[8, 3.5], [-6, 1.8]], speed: 1.3, content: carry a bag in the right hand, mode: kinematic}
  - {id: p6, path: [[-7, 4.5], [7, 4.5]], speed: 1.0, body: {height: 1.90, mass: 90, sex: male}}
  - {id: p7, path: [[6, 1.2], [-7, 1.2]], speed: 1.2, content: phone_call_left, start: 4.0, mode: kinematic}
