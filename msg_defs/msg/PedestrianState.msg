# One pedestrian animated by pacer_plus, at the stamp of the enclosing PedestrianStateArray.

uint8 MODE_PHYSICS=0
uint8 MODE_KINEMATIC=1

# Pedestrian id (frames are ped_<id>/<Body>, topics /pedestrians/<id>/...).
string id
# MODE_PHYSICS: the policy in MuJoCo; MODE_KINEMATIC: the planner's reference played directly.
uint8 mode
# Pelvis pose in the world frame of the header.
geometry_msgs/Pose pose
# Pelvis linear and angular velocity, world frame.
geometry_msgs/Twist twist
# Lying on the ground after a fall (physics mode).
bool fallen
# Re-initialised on its path after a fall within the last second.
bool recovering
# Falls so far.
uint32 falls
# Pelvis xy distance to where its trajectory is now (m).
float64 trajectory_error
# Mean body position error to the planned reference (m).
float64 tracking_error
# Virtual-assistant force on the pelvis this frame (N); 0 for unassisted physics.
float64 assist_force
# Assist torque on the pelvis this frame (N·m).
float64 assist_torque
# assist_force as a share of body weight.
float64 assist_force_bw
# Largest assist force of this pedestrian so far (N).
float64 assist_force_peak
# Share of this pedestrian's physics frames so far with the assist force above 5 % of body weight.
float64 assist_duty
# The assist let go after a vehicle contact or an external impulse: pure physics until it holds again.
bool assist_released
# A vehicle touches the body this frame.
bool vehicle_contact
