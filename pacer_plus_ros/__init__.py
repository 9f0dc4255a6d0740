"""pacer_plus ROS 2 node and message conversions (thin; all logic lives in pacer_plus_core).

``pacer_plus_ros.convert`` needs no ROS (duck-typed, tested with rosbags' message classes);
``pacer_plus_ros.pedestrian_node`` needs rclpy and the built ``pacer_plus`` interfaces.
"""
