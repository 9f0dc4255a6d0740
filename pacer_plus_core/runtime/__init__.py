"""Runtime: pedestrians animated over time (kinematic mode today; physics mode needs a policy)."""

from pacer_plus_core.runtime.kinematic import KinematicCrowd, Pedestrian

__all__ = ["KinematicCrowd", "Pedestrian"]
