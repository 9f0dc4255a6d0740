"""2-D pedestrian trajectories: timed paths on the ground plane, and a seeded sampler."""

from pacer_plus_core.trajectory.path import MAX_COORD, SPEED_RANGE, Trajectory, TrajectoryError
from pacer_plus_core.trajectory.sampler import SamplerConfig, sample_trajectory, sample_trajectory_on

__all__ = ["MAX_COORD", "SPEED_RANGE", "SamplerConfig", "Trajectory", "TrajectoryError", "sample_trajectory",
           "sample_trajectory_on"]
