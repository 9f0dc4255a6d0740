"""Shared pieces of the pacer_plus launch files (not a launch file itself)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

SHARE = get_package_share_directory("pacer_plus")
PARAMS = os.path.join(SHARE, "launch", "params", "pedestrian_node.yaml")


def node_arguments():
    """Launch arguments every pacer_plus launch file accepts (each with a default and a description)."""
    return [
        DeclareLaunchArgument("params_file", default_value=PARAMS, description="parameter YAML of the node"),
        DeclareLaunchArgument("policy", default_value="default",
                              description="policy file, 'default' (shipped) or 'none' (kinematic only)"),
        DeclareLaunchArgument("terrain", default_value="flat", description="terrain family"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="use /clock for ROS time"),
        DeclareLaunchArgument("publish_clock", default_value="false", description="publish /clock from the simulation"),
    ]


def pedestrian_node(name: str = "pedestrian_node", **extra):
    """The node with the common arguments applied (``extra``: more parameter overrides)."""
    overrides = {name: LaunchConfiguration(name) for name in ("policy", "terrain", "use_sim_time", "publish_clock")}
    return Node(package="pacer_plus", executable="pedestrian_node", name=name, output="screen",
                parameters=[LaunchConfiguration("params_file"), {**overrides, **extra}])
