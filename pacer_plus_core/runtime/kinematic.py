"""Kinematic pedestrians: the planner's full-body reference played back at 30 Hz, no physics.

This is the runtime's cheap level of detail and its fallback while no trained policy ships.
Each pedestrian is planned once from its trajectory and content; ``state(t)`` interpolates
nothing — it indexes the 30 fps plan, holding the last frame after the plan ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.planner import PlanResult, plan
from pacer_plus_core.trajectory import Trajectory


@dataclass(frozen=True)
class Pedestrian:
    """A pedestrian and its plan.

    Attributes:
        pid: identifier (used in topic and frame names).
        result: the planned reference.
        pos, rot: ``(T, 24, 3/4)`` world body poses of the plan.
        hinge, hinge_vel: ``(T, 69)`` joint angles and rates.
    """

    pid: str
    result: PlanResult
    pos: np.ndarray
    rot: np.ndarray
    hinge: np.ndarray
    hinge_vel: np.ndarray


class KinematicCrowd:
    """Pedestrians played back from their plans."""

    def __init__(self, height_fn=None) -> None:
        self.height_fn = height_fn
        self.pedestrians: dict[str, Pedestrian] = {}

    def add(self, pid: str, trajectory: Trajectory, content: MotionClip | None = None, part=None,
            content_start: float | None = None, duration: float | None = None) -> Pedestrian:  # fmt: skip
        """Plan and add a pedestrian (replacing one with the same id)."""
        result = plan(trajectory, content=content, part=part, content_start=content_start,
                      height_fn=self.height_fn, duration=duration)  # fmt: skip
        ref = result.reference
        pos, rot = forward_kinematics(ref.local_rot, ref.root_pos)
        hinge = mc.hinge_angles(ref)
        vel = np.gradient(np.unwrap(hinge, axis=0), 1.0 / cv.CONTROL_HZ, axis=0) if len(hinge) > 1 else hinge * 0
        ped = Pedestrian(pid, result, pos, rot, hinge, vel)
        self.pedestrians[pid] = ped
        return ped

    def remove(self, pid: str) -> None:
        """Drop a pedestrian (unknown ids are ignored)."""
        self.pedestrians.pop(pid, None)

    def state(self, t: float) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Every pedestrian's (positions, rotations, hinge angles, hinge rates) at time ``t``."""
        out = {}
        for pid, p in self.pedestrians.items():
            k = int(np.clip(round((t - p.result.start_time) * cv.CONTROL_HZ), 0, len(p.pos) - 1))
            out[pid] = (p.pos[k], p.rot[k], p.hinge[k], p.hinge_vel[k])
        return out
