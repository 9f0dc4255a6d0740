"""Node + ``ros2 bag record -s mcap`` of every pedestrian topic and TF.

``ros2 launch pacer_plus pedestrian_record.launch.py bag:=my_bag``
"""

import os
import sys

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

sys.path.insert(0, os.path.dirname(__file__))
from _common import node_arguments, pedestrian_node


def generate_launch_description():
    """Node and recorder."""
    return LaunchDescription([
        *node_arguments(),
        DeclareLaunchArgument("bag", default_value="pacer_plus_bag", description="output bag directory"),
        pedestrian_node(),
        ExecuteProcess(cmd=["ros2", "bag", "record", "-s", "mcap", "-o", LaunchConfiguration("bag"),
                            "--regex", "/pedestrians/.*|/tf|/tf_static|/clock"], output="screen"),
    ])  # fmt: skip
