# The standard evaluation suite: flat and mixed terrain, slow and normal speeds, the paper's
# body-part settings, and a video-style case with a confidence mask. 20 s cases.
cases:
  - {name: flat_walk_normal, terrain: flat, trajectory_seed: 1, speed: 1.3, part: whole}
  - {name: flat_walk_slow, terrain: flat, trajectory_seed: 2, speed: 0.8, part: whole}
  - {name: flat_upper_phone, terrain: flat, trajectory_seed: 3, speed: 1.2, content: phone_call_right, part: upper}
  - {name: flat_wave_right, terrain: flat, trajectory_seed: 4, speed: 1.0, content: wave_right, part: right_arm}
  - {name: flat_point_left, terrain: flat, trajectory_seed: 5, speed: 1.3, content: point_left, part: left_arm}
  - {name: mixed_walk_normal, terrain: mixed, terrain_seed: 0, trajectory_seed: 6, speed: 1.3, part: whole}
  - {name: mixed_walk_slow, terrain: mixed, terrain_seed: 1, trajectory_seed: 7, speed: 0.7, part: whole}
  - {name: curb_crossing_wave, terrain: curb, terrain_seed: 2, waypoints: [[0, -6], [0, 6], [4, 8]], speed: 1.2,
     content: wave_both, part: upper}
  - {name: video_confidence, terrain: flat, trajectory_seed: 8, speed: 1.1, part: confidence, confidence_seed: 3}
