# A wider falls-only probe suite (2026-12-15): 36 seeded 20 s cases in the standard suite's format, none of
# them the standard suite's. For ranking policies while the standard success is 0 (nine single rollouts
# are noisy):  pacer-plus eval --policy P --suite training/lab/probes/suite_wide.yaml --stops falls
# (read aggregate.frames_mean). Half the cases gesture, a third are on mixed terrain, a sixth on curbs.
cases:
  - {name: wide_00, terrain: flat, terrain_seed: 0, trajectory_seed: 100, speed: 0.6, content: wave_right, part: upper}
  - {name: wide_01, terrain: mixed, terrain_seed: 1, trajectory_seed: 101, speed: 0.97, part: whole}
  - {name: wide_02, terrain: curb, terrain_seed: 2, trajectory_seed: 102, speed: 1.34, content: wave_left, part: upper}
  - {name: wide_03, terrain: flat, terrain_seed: 3, trajectory_seed: 103, speed: 0.71, part: whole}
  - {name: wide_04, terrain: mixed, terrain_seed: 0, trajectory_seed: 104, speed: 1.08, content: wave_both, part: upper}
  - {name: wide_05, terrain: flat, terrain_seed: 1, trajectory_seed: 105, speed: 1.45, part: whole}
  - {name: wide_06, terrain: flat, terrain_seed: 2, trajectory_seed: 106, speed: 0.82, content: phone_call_left, part: upper}
  - {name: wide_07, terrain: mixed, terrain_seed: 3, trajectory_seed: 107, speed: 1.19, part: whole}
  - {name: wide_08, terrain: curb, terrain_seed: 0, trajectory_seed: 108, speed: 1.56, content: phone_call_right, part: upper}
  - {name: wide_09, terrain: flat, terrain_seed: 1, trajectory_seed: 109, speed: 0.93, part: whole}
  - {name: wide_10, terrain: mixed, terrain_seed: 2, trajectory_seed: 110, speed: 1.3, content: texting, part: upper}
  - {name: wide_11, terrain: flat, terrain_seed: 3, trajectory_seed: 111, speed: 0.67, part: whole}
  - {name: wide_12, terrain: flat, terrain_seed: 0, trajectory_seed: 112, speed: 1.04, content: point_left, part: upper}
  - {name: wide_13, terrain: mixed, terrain_seed: 1, trajectory_seed: 113, speed: 1.41, part: whole}
  - {name: wide_14, terrain: curb, terrain_seed: 2, trajectory_seed: 114, speed: 0.78, content: point_right, part: upper}
  - {name: wide_15, terrain: flat, terrain_seed: 3, trajectory_seed: 115, speed: 1.15, part: whole}
  - {name: wide_16, terrain: mixed, terrain_seed: 0, trajectory_seed: 116, speed: 1.52, content: hail_taxi, part: upper}
  - {name: wide_17, terrain: flat, terrain_seed: 1, trajectory_seed: 117, speed: 0.89, part: whole}
  - {name: wide_18, terrain: flat, terrain_seed: 2, trajectory_seed: 118, speed: 1.26, content: stop_palm, part: upper}
  - {name: wide_19, terrain: mixed, terrain_seed: 3, trajectory_seed: 119, speed: 0.63, part: whole}
  - {name: wide_20, terrain: curb, terrain_seed: 0, trajectory_seed: 120, speed: 1.0, content: check_watch, part: upper}
  - {name: wide_21, terrain: flat, terrain_seed: 1, trajectory_seed: 121, speed: 1.37, part: whole}
  - {name: wide_22, terrain: mixed, terrain_seed: 2, trajectory_seed: 122, speed: 0.74, content: carry_bag_right, part: upper}
  - {name: wide_23, terrain: flat, terrain_seed: 3, trajectory_seed: 123, speed: 1.11, part: whole}
  - {name: wide_24, terrain: flat, terrain_seed: 0, trajectory_seed: 124, speed: 1.48, content: hands_in_pockets, part: upper}
  - {name: wide_25, terrain: mixed, terrain_seed: 1, trajectory_seed: 125, speed: 0.85, part: whole}
  - {name: wide_26, terrain: curb, terrain_seed: 2, trajectory_seed: 126, speed: 1.22, content: arms_crossed, part: upper}
  - {name: wide_27, terrain: flat, terrain_seed: 3, trajectory_seed: 127, speed: 1.59, part: whole}
  - {name: wide_28, terrain: mixed, terrain_seed: 0, trajectory_seed: 128, speed: 0.96, content: talking_hands, part: upper}
  - {name: wide_29, terrain: flat, terrain_seed: 1, trajectory_seed: 129, speed: 1.33, part: whole}
  - {name: wide_30, terrain: flat, terrain_seed: 2, trajectory_seed: 130, speed: 0.7, content: scratch_head, part: upper}
  - {name: wide_31, terrain: mixed, terrain_seed: 3, trajectory_seed: 131, speed: 1.07, part: whole}
  - {name: wide_32, terrain: curb, terrain_seed: 0, trajectory_seed: 132, speed: 1.44, content: look_around, part: upper}
  - {name: wide_33, terrain: flat, terrain_seed: 1, trajectory_seed: 133, speed: 0.81, part: whole}
  - {name: wide_34, terrain: mixed, terrain_seed: 2, trajectory_seed: 134, speed: 1.18, content: wave_right, part: upper}
  - {name: wide_35, terrain: flat, terrain_seed: 3, trajectory_seed: 135, speed: 1.55, part: whole}
