"""2-D pedestrian trajectories: timed paths on the ground plane."""

from pacer_plus_core.trajectory.path import Trajectory, TrajectoryError

__all__ = ["Trajectory", "TrajectoryError"]
