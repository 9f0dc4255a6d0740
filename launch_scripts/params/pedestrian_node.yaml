# Parameters of pacer_plus' pedestrian_node (descriptions: `ros2 param describe /pedestrian_node <name>`);
# `/**` applies them to every node that loads this file (also the shards pedestrian_node_<k>).
/**:
  ros__parameters:
    policy: default            # shipped policy; a path; or "none" for kinematic pedestrians only
    assist: -1.0               # virtual-assistant scale 0-1 (pelvis wrench, in assist_force); < 0: the policy file's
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
    sumo_config: ""            # SUMO co-simulation: a .sumocfg, "town" (generated 4x4 grid) or "" (off)
    sumo_focus: ""             # x,y of the level-of-detail focus ("" = the junction nearest the centre)
    sumo_focus_vehicle: ""     # the focus follows this SUMO vehicle (ego car), e.g. veh0
    sumo_physics_radius: 30.0
    sumo_kinematic_radius: 60.0
    sumo_max_physics: 10
    sumo_seed: 42
    sumo_wave_at_stopped_cars: false
    shard: "0/1"               # k/N: shard k of N nodes splitting the pedestrians (pedestrian_shards.launch.py)
