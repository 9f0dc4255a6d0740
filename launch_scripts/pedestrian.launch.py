"""The pedestrian node alone: ``ros2 launch pacer_plus pedestrian.launch.py [policy:=none] [terrain:=curb]``."""

import os
import sys

from launch import LaunchDescription

sys.path.insert(0, os.path.dirname(__file__))
from _common import node_arguments, pedestrian_node


def generate_launch_description():
    """Node + its arguments."""
    return LaunchDescription([*node_arguments(), pedestrian_node()])
