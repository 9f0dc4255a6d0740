<?xml version="1.0"?>
<package format="3">
  <!-- CI-only stand-in: tf2_msgs is not on PyPI. Same one-line definition, hence the same type hash. -->
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>Test-only build of tf2_msgs/TFMessage for CI without apt ROS.</description>
  <maintainer email="dev@pacer-plus.invalid">pacer_plus developers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
