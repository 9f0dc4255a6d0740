"""The ``pedestrian_node``'s parameters, and how shards of one street split its pedestrians."""

from __future__ import annotations

import zlib
from dataclasses import dataclass

PARAMETERS = {
    "policy": ("default", "policy file; 'default' = the shipped one, 'none' = kinematic only"),
    "assist": (-1.0, "virtual-assistant scale of the policy (0-1, a capped pelvis wrench toward the reference, "
               "in each state's assist_force; 0 = unassisted physics); negative = the policy file's"),
    "assist_boost": (-1.0, "the assist's scale for a body about to fall (0-1; 0 = no boost); negative = the policy "
                     "file's"),
    "rate": (30.0, "control and publication rate (Hz); the simulation always advances 1/30 s per tick"),
    "frame_id": ("map", "world frame of paths in and of TF / markers out"),
    "terrain": ("flat", "terrain family (flat, curb, ramp, ...)"),
    "terrain_seed": (0, "seed of the terrain"),
    "default_height": (1.72, "stature of pedestrians spawned from a bare path (m)"),
    "default_mass": (68.0, "mass of pedestrians spawned from a bare path (kg)"),
    "default_sex": ("male", "male or female"),
    "default_speed": (1.3, "walking speed for paths without stamps (m/s)"),
    "default_mode": ("physics", "mode of new pedestrians: physics or kinematic"),
    "topic_prefix": ("/pedestrians", "prefix of every pedestrian topic and service"),
    "publish_body_tf": (
        True,
        "TF for every body; false: only <frame_id> -> ped_<id>/Pelvis (robot_state_publisher "
        "adds the rest from joint_states)",
    ),
    "publish_clock": (False, "publish /clock from the simulation time"),
    "record": (False, "also record everything to a rosbag2/MCAP bag"),
    "bag_path": ("pacer_plus_bag", "bag directory when record is true (must not exist)"),
    "discovery_period": (0.5, "seconds between scans for new <prefix>/<id>/path topics"),
    "sumo_config": ("", "SUMO co-simulation: a .sumocfg file, 'town' (a generated 4x4 grid town) or '' (off)"),
    "sumo_focus": (
        "",
        "x,y of the level-of-detail focus, e.g. the ego car (default: the junction nearest the "
        "network's centre); settable at run time",
    ),
    "sumo_focus_vehicle": ("", "the focus follows this SUMO vehicle (an ego car) while it drives ('' = none)"),
    "sumo_physics_radius": (30.0, "SUMO pedestrians this close to the focus become physics pedestrians (m)"),
    "sumo_kinematic_radius": (60.0, "... this close: full-body kinematic pedestrians (m; 0: none)"),
    "sumo_max_physics": (10, "at most this many physics pedestrians taken over from SUMO"),
    "sumo_seed": (42, "SUMO's seed (and the generated town's)"),
    "sumo_wave_at_stopped_cars": (False, "pacer_plus pedestrians wave at a car that stopped within 12 m"),
    "shard": ("0/1", "k/N: this node is shard k of N nodes that split one street's pedestrians by id "
              "(pedestrian_shards.launch.py); 0/1: all of them"),
}
FIXED = ("frame_id", "topic_prefix", "terrain", "terrain_seed", "record", "bag_path", "policy", "assist",
         "assist_boost", "shard")
"""Parameters read once at start-up (with every ``sumo_*`` one but ``sumo_focus``)."""


@dataclass(frozen=True)
class Shard:
    """Shard ``index`` of ``count`` nodes that split one street's pedestrians (parameter ``shard``).

    A pedestrian belongs to shard ``crc32(id) % count``: every node computes the same owner, so the
    owner alone subscribes to its path and motion topics, applies its commands and publishes it;
    shard 0 also serves the spawn and remove services and hands another shard's request on as a
    command.
    """

    index: int = 0
    count: int = 1

    @staticmethod
    def parse(text: str) -> Shard:
        """``"k/N"`` → ``Shard(k, N)``; ``ValueError`` naming the parameter otherwise."""
        try:
            k, n = (int(v) for v in str(text).split("/"))
        except ValueError:
            raise ValueError(f"shard: {text!r} is not k/N (e.g. 0/2)") from None
        if not (n >= 1 and 0 <= k < n):
            raise ValueError(f"shard: {text!r} needs N >= 1 and 0 <= k < N")
        return Shard(k, n)

    def owner(self, pid: str) -> int:
        """The shard a pedestrian id belongs to."""
        return zlib.crc32(str(pid).encode()) % self.count

    def owns(self, pid: str) -> bool:
        """Whether this shard runs ``pid``."""
        return self.count == 1 or self.owner(pid) == self.index
