"""A runtime pedestrian: its mode, its published state, its mutable record and kinematic playback."""

from __future__ import annotations

import enum
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.control import ASSIST_DUTY_BW
from pacer_plus_core.env.observations import previous_poses
from pacer_plus_core.env.references import BLEND_S, ReferencePool, apply_blend, blend_keep, blend_offsets
from pacer_plus_core.humanoid.body import BodyParams
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.planner import PlanResult
from pacer_plus_core.trajectory import Trajectory

log = logging.getLogger("pacer_plus.runtime")


class Mode(enum.StrEnum):
    """How a pedestrian is animated."""

    PHYSICS = "physics"
    KINEMATIC = "kinematic"


@dataclass(frozen=True)
class PedestrianState:
    """One pedestrian at one frame.

    Attributes:
        pid: identifier.
        mode: the mode it is animated in now (``kinematic`` when physics was asked for without a policy).
        pos, rot: ``(24, 3)`` / ``(24, 4)`` world body positions and rotations (w-first).
        hinge, hinge_vel: ``(69,)`` joint angles (rad) and rates (rad/s), ``JOINT_NAMES`` order.
        vel, angvel: pelvis linear and angular velocity (world frame).
        fallen: on the ground after a fall (physics only).
        recovering: re-initialised after a fall within the last second.
        falls: falls so far.
        traj_error: pelvis xy distance to where the trajectory is now (m).
        tracking_error: mean body position error to the reference (m).
        assist_force: the assist's pelvis force this frame (N; 0 for unassisted policies).
        warnings: problems met while planning this pedestrian (e.g. content that failed).
        assist_torque: the assist's pelvis torque this frame (N·m).
        assist_force_bw: ``assist_force`` as a share of body weight.
        assist_peak: the largest assist force of this pedestrian so far (N).
        assist_duty: share of this pedestrian's physics frames so far with the assist force above
            ``control.ASSIST_DUTY_BW`` of body weight.
        assist_released: the assist has let go after a vehicle contact or an impulse and not yet
            taken hold again (the body is under pure physics).
        vehicle_contact: a vehicle touches the body this frame.
    """

    pid: str
    mode: Mode
    pos: np.ndarray
    rot: np.ndarray
    hinge: np.ndarray
    hinge_vel: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray
    fallen: bool
    recovering: bool
    falls: int
    traj_error: float
    tracking_error: float
    assist_force: float
    warnings: tuple[str, ...] = ()
    assist_torque: float = 0.0
    assist_force_bw: float = 0.0
    assist_peak: float = 0.0
    assist_duty: float = 0.0
    assist_released: bool = False
    vehicle_contact: bool = False

    @property
    def qpos(self) -> np.ndarray:
        """MuJoCo ``qpos (76,)`` of this pose (free joint at the pelvis, then the hinges): for rendering."""
        return np.concatenate([self.pos[0], self.rot[0], self.hinge])


@dataclass
class Pedestrian:
    """The runtime's mutable record of one pedestrian (``Simulation.pedestrians``; read out as ``PedestrianState``)."""

    pid: str
    mode: Mode
    body: BodyParams
    trajectory: Trajectory
    content: str | MotionClip | None
    parts: str | tuple[str, ...] | None
    start_time: float
    result: PlanResult | None = None
    pool: ReferencePool | None = None
    offset_tick: int = 0
    plan_start_tick: int = 0
    data: mujoco.MjData | None = None
    model: mujoco.MjModel | None = None  # its own copy when the world has vehicle slots (their sizes vary)
    pos: np.ndarray = field(default_factory=lambda: np.zeros((cv.NUM_BODIES, 3)))
    rot: np.ndarray = field(default_factory=lambda: np.tile([1.0, 0, 0, 0], (cv.NUM_BODIES, 1)))
    prev_pos: np.ndarray = field(default_factory=lambda: np.zeros((cv.NUM_BODIES, 3)))
    prev_rot: np.ndarray = field(default_factory=lambda: np.tile([1.0, 0, 0, 0], (cv.NUM_BODIES, 1)))
    hinge: np.ndarray = field(default_factory=lambda: np.zeros(cv.NUM_DOF))
    hinge_vel: np.ndarray = field(default_factory=lambda: np.zeros(cv.NUM_DOF))
    active: bool = False
    fallen_at: float | None = None
    recovered_at: float | None = None
    falls: int = 0
    blend: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None  # offsets (pos, rot, hinge), start tick
    shown: tuple[ReferencePool, int] | None = None  # the pool and frame ``pos`` is exactly (None: other poses)
    assist_force: float = 0.0
    assist_torque: float = 0.0
    assist_peak: float = 0.0
    assist_frames: int = 0  # physics frames so far
    assist_busy: int = 0  # of those, frames above control.ASSIST_DUTY_BW of body weight
    released_at: float | None = None  # when the assist let go (None: holding)
    disturbed_at: float = -np.inf  # the last vehicle contact or impulse
    impulse: np.ndarray | None = None  # an external push to apply over the next frame (N·s)
    vehicle_contact: bool = False
    touched: bool = False  # a car touched the body before this frame's physics
    warnings: list[str] = field(default_factory=list)


def start_from_reference_velocities(p: Pedestrian, f: int) -> None:
    """Previous poses that make the first finite-difference velocities the reference's at ``f``.

    The training environment's reset starts the same way (``observations.previous_poses``).
    """
    p.prev_pos, p.prev_rot = previous_poses(p.pos, p.rot, p.pool.body.vel[f], p.pool.body.angvel[f])


def start_blend(p: Pedestrian, shown: tuple[np.ndarray, np.ndarray, np.ndarray], f: int, tick: int) -> None:
    """Blend from the ``shown`` (pos, rot, hinge) into the reference at frame ``f`` over ``BLEND_S``."""
    p.blend = (*blend_offsets(shown, (p.pool.body.pos[f], p.pool.body.rot[f], p.pool.hinge[f])), tick)


def step_kinematic(p: Pedestrian, f: int, tick: int) -> None:
    """Show the reference's frame ``f`` (blended from the last shown pose while a blend runs)."""
    p.prev_pos, p.prev_rot = p.pos, p.rot
    pos, quat, hinge = p.pool.body.pos[f], p.pool.body.rot[f], p.pool.hinge[f]
    p.hinge_vel = p.pool.hinge_vel[f]
    if p.blend is not None:  # decay the offset from the last shown pose (inertialisation-like)
        *offsets, start = p.blend
        if tick - start >= BLEND_S * cv.CONTROL_HZ:
            p.blend = None
        else:
            pos, quat, hinge = apply_blend(pos, quat, hinge, offsets, blend_keep(tick - start))
    p.pos, p.rot, p.hinge = pos, quat, hinge  # views of the plan (read-only use) unless blended
    p.shown = (p.pool, f) if p.blend is None else None
    p.assist_force = p.assist_torque = 0.0


def set_inputs(peds: list[Pedestrian], ctrl: np.ndarray, force: np.ndarray, torque: np.ndarray,
               weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Load each physics pedestrian's PD targets, assist wrench and pending push into its ``MjData``.

    Counts each one's assist; returns the force norms, weights and torque norms (``AssistTally.add``).
    """
    force_norm, torque_norm = np.linalg.norm(force, axis=1), np.linalg.norm(torque, axis=1)
    for i, p in enumerate(peds):
        d = p.data
        d.ctrl[:] = ctrl[i]
        push = np.zeros(3) if p.impulse is None else p.impulse / cv.CONTROL_DT
        p.impulse = None
        d.xfrc_applied[1, :3], d.xfrc_applied[1, 3:] = force[i] + push, torque[i]
        p.assist_force, p.assist_torque = float(force_norm[i]), float(torque_norm[i])
        p.assist_peak = max(p.assist_peak, p.assist_force)
        p.assist_frames += 1
        p.assist_busy += int(p.assist_force > ASSIST_DUTY_BW * weights[i])
    return force_norm, weights, torque_norm


def read_poses(peds: list[Pedestrian]) -> np.ndarray:
    """Take each physics pedestrian's pose from its ``MjData`` after a step; returns the positions ``(N, 24, 3)``."""
    for p in peds:
        d = p.data
        p.prev_pos, p.prev_rot = p.pos, p.rot
        p.pos, p.rot = d.xpos[1 : 1 + cv.NUM_BODIES].copy(), d.xquat[1 : 1 + cv.NUM_BODIES].copy()
        p.shown = None
        p.hinge, p.hinge_vel = d.qpos[7:].copy(), d.qvel[6:].copy()
    return np.array([p.pos for p in peds])


def flag_falls(peds: list[Pedestrian], down: np.ndarray, now: float) -> int:
    """Flag the pedestrians that are ``down`` now and were up; end recovering flags after 1 s.

    Returns how many fell in this frame.
    """
    new = 0
    for p, is_down in zip(peds, down, strict=True):
        if p.recovered_at is not None and now - p.recovered_at >= 1.0:
            p.recovered_at = None
        if p.fallen_at is None and is_down:
            p.fallen_at, p.falls, new = now, p.falls + 1, new + 1
            log.info("pedestrian %s fell at t=%.2f s", p.pid, now)
    return new


NO_POLICY = "no policy loaded: physics pedestrians run KINEMATIC (planner playback, no physics)"


class StateBatch(Sequence):
    """The states of many pedestrians at one frame: a sequence of ``PedestrianState`` kept as arrays.

    ``Simulation.states`` returns one. Indexing or iterating gives ``PedestrianState`` objects (made
    when asked for); the recorder and the ROS node read the arrays (``pos (N, 24, 3)``, ``rot``,
    ``hinge (N, 69)``, ``hinge_vel``, ``vel (N, 3)``, ``angvel``, ``numbers (N, 7)``: trajectory and
    tracking error, assist force, torque, share of body weight, peak and duty) and the per-pedestrian
    lists (``pids``, ``modes``, ``flags``: fallen, recovering, falls, assist released, vehicle
    contact; ``warnings``), so a frame of 1,000 pedestrians makes no object per pedestrian.
    """

    __slots__ = ("angvel", "flags", "hinge", "hinge_vel", "modes", "numbers", "pids", "pos", "rot", "vel", "warnings")
    NUMBERS = ("traj_error", "tracking_error", "assist_force", "assist_torque", "assist_force_bw", "assist_peak",
               "assist_duty")  # fmt: skip

    def __init__(self, pids, modes, pos, rot, hinge, hinge_vel, vel, angvel, numbers, flags, warnings) -> None:
        self.pids, self.modes, self.pos, self.rot, self.hinge, self.hinge_vel = pids, modes, pos, rot, hinge, hinge_vel
        self.vel, self.angvel, self.numbers, self.flags, self.warnings = vel, angvel, numbers, flags, warnings

    def __len__(self) -> int:
        return len(self.pids)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(i)
        fallen, recovering, falls, released, touched = self.flags[i]
        x = self.numbers[i].tolist()
        return PedestrianState(self.pids[i], self.modes[i], self.pos[i], self.rot[i], self.hinge[i], self.hinge_vel[i],
                               self.vel[i], self.angvel[i], fallen, recovering, falls, x[0], x[1], x[2],
                               self.warnings[i], assist_torque=x[3], assist_force_bw=x[4], assist_peak=x[5],
                               assist_duty=x[6], assist_released=released, vehicle_contact=touched)  # fmt: skip

    @classmethod
    def empty(cls) -> StateBatch:
        """No pedestrians."""
        z = np.zeros
        return cls([], [], z((0, cv.NUM_BODIES, 3)), z((0, cv.NUM_BODIES, 4)), z((0, cv.NUM_DOF)), z((0, cv.NUM_DOF)),
                   z((0, 3)), z((0, 3)), z((0, len(cls.NUMBERS))), [], [])  # fmt: skip

    @classmethod
    def of(cls, states: Sequence) -> StateBatch:
        """A batch of ``states``: a ``StateBatch`` as it is, or ``PedestrianState`` objects."""
        if isinstance(states, StateBatch):
            return states
        states = list(states)
        if not states:
            return cls.empty()
        cols = {k: np.array([getattr(s, k) for s in states]) for k in ("pos", "rot", "hinge", "hinge_vel", "vel",
                                                                          "angvel")}  # fmt: skip
        numbers = np.array([[getattr(s, k) for k in cls.NUMBERS] for s in states], dtype=np.float64)
        flags = [(s.fallen, s.recovering, s.falls, s.assist_released, s.vehicle_contact) for s in states]
        return cls([s.pid for s in states], [s.mode for s in states], numbers=numbers, flags=flags,
                   warnings=[s.warnings for s in states], **cols)  # fmt: skip

    @classmethod
    def join(cls, batches: Sequence[StateBatch]) -> StateBatch:
        """One batch of several (in order)."""
        batches = [b for b in batches if len(b)]
        if len(batches) < 2:
            return batches[0] if batches else cls.empty()

        def cat(k):
            return np.concatenate([getattr(b, k) for b in batches])

        def chain(k):
            return [x for b in batches for x in getattr(b, k)]

        return cls(chain("pids"), chain("modes"), cat("pos"), cat("rot"), cat("hinge"), cat("hinge_vel"), cat("vel"),
                   cat("angvel"), cat("numbers"), chain("flags"), chain("warnings"))  # fmt: skip


def read_states(peds: list[Pedestrian], frames: list[int], physics: list[bool], weights: list[float],
                no_policy: bool) -> StateBatch:  # fmt: skip
    """The states of ``peds`` (at plan frames ``frames``; ``physics``: run by the policy; ``weights`` in N).

    ``np.array`` of a list of equal arrays stacks them at a third of ``np.stack``'s cost (1,000 pedestrians).
    """
    pos, rot_all = np.array([p.pos for p in peds]), np.array([p.rot for p in peds])
    prev_root, prev_rot = np.array([p.prev_pos[0] for p in peds]), np.array([p.prev_rot[0] for p in peds])
    hinge, hinge_vel = np.array([p.hinge for p in peds]), np.array([p.hinge_vel for p in peds])
    traj_now = np.array([p.pool.traj_now[f] for p, f in zip(peds, frames, strict=True)])
    vel = (pos[:, 0] - prev_root) / cv.CONTROL_DT
    angvel = rot.angular_velocity(prev_rot, rot_all[:, 0], cv.CONTROL_DT)
    numbers = np.zeros((len(peds), len(StateBatch.NUMBERS)))
    numbers[:, 0] = np.linalg.norm(pos[:, 0, :2] - traj_now, axis=-1)
    # the tracking error; 0 where the pose shown is the reference frame itself (a kinematic pedestrian)
    off = [i for i, (p, f) in enumerate(zip(peds, frames, strict=True))
           if p.shown is None or p.shown[0] is not p.pool or p.shown[1] != f]  # fmt: skip
    if off:
        ref_pos = np.array([peds[i].pool.body.pos[frames[i]] for i in off])
        numbers[off, 1] = np.linalg.norm(pos[off] - ref_pos, axis=-1).mean(axis=1)
    modes = [Mode.PHYSICS if phys else Mode.KINEMATIC for phys in physics]
    flags = [(p.fallen_at is not None, p.recovered_at is not None, p.falls, p.released_at is not None,
              p.vehicle_contact) for p in peds]  # fmt: skip
    no_policy_warning = (NO_POLICY,) if no_policy else ()
    warnings = [tuple(p.warnings) + no_policy_warning if p.mode is Mode.PHYSICS else tuple(p.warnings) for p in peds]
    # kept after a switch to kinematic
    numbers[:, 5:] = [(p.assist_peak, p.assist_busy / max(p.assist_frames, 1)) for p in peds]
    if any(physics):
        rows = [i for i, phys in enumerate(physics) if phys]
        numbers[rows, 2:5] = [(peds[i].assist_force, peds[i].assist_torque, peds[i].assist_force / weights[i])
                              for i in rows]  # fmt: skip
    return StateBatch([p.pid for p in peds], modes, pos, rot_all, hinge, hinge_vel, vel, angvel, numbers, flags,
                      warnings)  # fmt: skip
