"""Node + one robot_state_publisher per listed pedestrian + RViz.

``ros2 launch pacer_plus pedestrian_rviz.launch.py pedestrians:=alice,bob``: each listed id gets a
robot_state_publisher (URDF of the default body, ``frame_prefix ped_<id>/``, fed by
``/pedestrians/<id>/joint_states``); the node then publishes only ``map → ped_<id>/Pelvis``.
Pedestrians not listed still show as markers, and as RobotModels through their latched
``robot_description`` topic with the node's full TF (``publish_body_tf:=true``).
"""

import os
import sys

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

sys.path.insert(0, os.path.dirname(__file__))
from _common import SHARE, node_arguments, pedestrian_node


def _publishers(context):
    from pacer_plus_core.humanoid import build_humanoid

    urdf = build_humanoid().urdf()
    ids = [i for i in LaunchConfiguration("pedestrians").perform(context).split(",") if i]
    return [Node(package="robot_state_publisher", executable="robot_state_publisher", name=f"rsp_{pid}",
                 parameters=[{"robot_description": urdf, "frame_prefix": f"ped_{pid}/"}],
                 remappings=[("joint_states", f"/pedestrians/{pid}/joint_states"),
                             ("robot_description", f"/pedestrians/{pid}/robot_description_rsp")])
            for pid in ids]  # fmt: skip


def generate_launch_description():
    """Node, state publishers, RViz."""
    return LaunchDescription([
        *node_arguments(),
        DeclareLaunchArgument("pedestrians", default_value="alice",
                              description="comma-separated ids that get a robot_state_publisher"),
        DeclareLaunchArgument("rviz_config", default_value=os.path.join(SHARE, "launch", "pedestrians.rviz"),
                              description="RViz configuration"),
        pedestrian_node(publish_body_tf=False),
        OpaqueFunction(function=_publishers),
        Node(package="rviz2", executable="rviz2", arguments=["-d", LaunchConfiguration("rviz_config")]),
    ])  # fmt: skip
