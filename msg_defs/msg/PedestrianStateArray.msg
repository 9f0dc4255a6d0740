# Every pedestrian pacer_plus animates, once per 30 Hz frame.
std_msgs/Header header
PedestrianState[] pedestrians
