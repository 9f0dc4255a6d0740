"""Co-simulation with SUMO traffic: the node in SUMO mode + RViz.

``ros2 launch pacer_plus pedestrian_sumo.launch.py [sumo_config:=town|FILE.sumocfg]
[sumo_focus:=x,y] [sumo_physics_radius:=30] [sumo_kinematic_radius:=60] [sumo_max_physics:=10]
[rviz:=true]``: SUMO (libsumo, inside the node's process) runs the traffic of ``sumo_config``
(``town``: a generated 4x4 grid with 50 cars and 50 pedestrians); SUMO pedestrians near the focus
become pacer_plus pedestrians (``/pedestrians/sumo_<person>/...``), paths published on
``/pedestrians/<id>/path`` spawn pedestrians that SUMO's cars see; traffic on ``/sumo/markers``.
Move the focus with an ego car: ``ros2 param set /pedestrian_node sumo_focus "x,y"``.
"""

import os
import sys

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

sys.path.insert(0, os.path.dirname(__file__))
from _common import SHARE, node_arguments, pedestrian_node

SUMO_ARGUMENTS = {
    "sumo_config": ("town", "a .sumocfg file, or 'town' for a generated 4x4 grid town"),
    "sumo_focus": ("", "x,y of the level-of-detail focus (default: the junction nearest the network's centre)"),
    "sumo_focus_vehicle": ("", "the focus follows this SUMO vehicle (an ego car) while it drives"),
    "sumo_physics_radius": ("30.0", "SUMO pedestrians this close to the focus become physics pedestrians (m)"),
    "sumo_kinematic_radius": ("60.0", "... this close: full-body kinematic pedestrians (m; 0: none)"),
    "sumo_max_physics": ("10", "at most this many physics pedestrians"),
    "sumo_seed": ("42", "SUMO's seed"),
    "sumo_wave_at_stopped_cars": ("false", "pedestrians wave at a car that stopped within 12 m"),
}


def _value(name: str):
    """Launch values are YAML-parsed; the two text parameters must stay text ("" is not None)."""
    text = name in ("sumo_config", "sumo_focus", "sumo_focus_vehicle")
    return ParameterValue(LaunchConfiguration(name), value_type=str) if text else LaunchConfiguration(name)


def generate_launch_description():
    """Node (SUMO mode), RViz."""
    return LaunchDescription([
        *node_arguments(),
        *[DeclareLaunchArgument(k, default_value=v, description=d) for k, (v, d) in SUMO_ARGUMENTS.items()],
        DeclareLaunchArgument("rviz", default_value="true", description="start RViz"),
        DeclareLaunchArgument("rviz_config", default_value=os.path.join(SHARE, "launch", "sumo.rviz"),
                              description="RViz configuration"),
        pedestrian_node(**{k: _value(k) for k in SUMO_ARGUMENTS}),
        Node(package="rviz2", executable="rviz2", arguments=["-d", LaunchConfiguration("rviz_config")],
             condition=IfCondition(LaunchConfiguration("rviz"))),
    ])  # fmt: skip
