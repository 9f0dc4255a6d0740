"""pacer_plus ROS 2 node and message conversions (thin; all logic lives in pacer_plus_core).

The node (``pacer_plus_ros.pedestrian_node``) arrives with the ROS issue; this package is installed
now so that the ROS package layout (``CMakeLists.txt``) is complete.
"""
