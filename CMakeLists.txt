cmake_minimum_required(VERSION 3.8)
# The ROS package is `pacer_plus`; it must differ from the two Python packages it installs
# (ament_cmake_python creates a target per Python package and rosidl one per project).
project(pacer_plus)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)

# Interfaces live in msg_defs/{msg,srv}; rosidl derives the interface kind from the folder name.
file(GLOB _msgs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS msg_defs/msg/*.msg)
file(GLOB _srvs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS msg_defs/srv/*.srv)
if(_msgs OR _srvs)
  find_package(builtin_interfaces REQUIRED)
  find_package(std_msgs REQUIRED)
  find_package(geometry_msgs REQUIRED)
  find_package(nav_msgs REQUIRED)
  rosidl_generate_interfaces(${PROJECT_NAME}
    ${_msgs} ${_srvs}
    DEPENDENCIES builtin_interfaces std_msgs geometry_msgs nav_msgs)
endif()

ament_python_install_package(pacer_plus_core)
ament_python_install_package(pacer_plus_ros)

set(_node_scripts scripts/pedestrian_node)
if(_node_scripts)
  install(PROGRAMS ${_node_scripts} DESTINATION lib/${PROJECT_NAME})
endif()
install(DIRECTORY launch_scripts/ DESTINATION share/${PROJECT_NAME}/launch)

if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  ament_add_pytest_test(core_tests tests TIMEOUT 900)
endif()

ament_package()
