"""Runtime: pedestrians animated over time, in physics or kinematic mode (``Simulation``)."""

from pacer_plus_core.runtime.pedestrian import NO_POLICY, Mode, PedestrianState, StateBatch
from pacer_plus_core.runtime.simulation import Simulation

__all__ = ["NO_POLICY", "Mode", "PedestrianState", "Simulation", "StateBatch"]
