# Spawn, update or remove a pedestrian animated by pacer_plus (topic /pedestrians/command).

uint8 SPAWN=0
uint8 UPDATE=1
uint8 REMOVE=2

uint8 action
# Pedestrian id: frames ped_<id>/<Body>, topics /pedestrians/<id>/...; no spaces or '/'.
string id
# Body (SPAWN only): stature (m) and mass (kg); 0 takes the node's default. sex: "male", "female" or "".
float64 height
float64 mass
string sex
# Path in the node's frame (empty: keep the current one). Non-zero stamps give arrival times,
# zero stamps mean "walk at speed".
nav_msgs/Path path
# Walking speed (m/s) for paths without stamps; 0 takes the node's default.
float64 speed
# Content: a text prompt ("wave with the right hand") or a library clip name; "" for none.
string content
# Body-part preset the content drives ("right_arm", "upper_body", ...); "" uses the content's own.
string parts
# Alternatively the body or joint names the content drives (overrides parts when not empty).
string[] joints
# Seconds from now until the pedestrian appears (SPAWN).
float64 start_delay
# "physics" or "kinematic"; "" keeps the current mode (physics for SPAWN).
string mode
