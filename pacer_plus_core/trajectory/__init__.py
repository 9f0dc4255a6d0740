"""2-D pedestrian trajectories: timed paths on the ground plane, and a seeded sampler."""

from pacer_plus_core.trajectory.path import (
           MAX_COORD,
           SPEED_RANGE,
           TURN_IN_PLACE_S,
           Trajectory,
           TrajectoryError,
           turn_first,
)
from pacer_plus_core.trajectory.sampler import SamplerConfig, next_path, sample_trajectory, sample_trajectory_on

__all__ = ["MAX_COORD", "SPEED_RANGE", "TURN_IN_PLACE_S", "SamplerConfig", "Trajectory", "TrajectoryError",
           "next_path", "sample_trajectory", "sample_trajectory_on", "turn_first"]
