# Parameters of pacer_plus' pedestrian_node (descriptions: `ros2 param describe /pedestrian_node <name>`).
pedestrian_node:
  ros__parameters:
    policy: default            # shipped policy; a path; or "none" for kinematic pedestrians only
    rate: 30.0                 # Hz
    frame_id: map
    terrain: flat              # flat, curb, ramp, gutter, smooth_slope, ...
    terrain_seed: 0
    default_height: 1.72
    default_mass: 68.0
    default_sex: male
    default_speed: 1.3
    default_mode: physics
    topic_prefix: /pedestrians
    publish_body_tf: true      # false: only map -> ped_<id>/Pelvis (robot_state_publisher does the rest)
    publish_clock: false
    record: false
    bag_path: pacer_plus_bag
    discovery_period: 0.5
