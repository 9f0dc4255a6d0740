"""One street's pedestrians split over several node processes.

``ros2 launch pacer_plus pedestrian_shards.launch.py processes:=2``: node ``pedestrian_node_<k>``
is shard ``k/N`` (parameter ``shard``) and runs the pedestrians whose id hashes to it, so the
topics are those of a single node (``/pedestrians/<id>/...``, ``/tf``, markers; each shard
publishes its own ``/pedestrians/states`` array), and shard 0 serves the spawn and remove services.
"""

import os
import sys

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration

sys.path.insert(0, os.path.dirname(__file__))
from _common import node_arguments, pedestrian_node


def _shards(context):
    count = int(LaunchConfiguration("processes").perform(context))
    if count < 1:
        raise ValueError(f"processes: {count} must be >= 1")
    return [pedestrian_node(name=f"pedestrian_node_{k}", shard=f"{k}/{count}") for k in range(count)]


def generate_launch_description():
    """The shards and their arguments."""
    return LaunchDescription([
        *node_arguments(),
        DeclareLaunchArgument("processes", default_value="2", description="node processes sharing the pedestrians"),
        OpaqueFunction(function=_shards),
    ])  # fmt: skip
