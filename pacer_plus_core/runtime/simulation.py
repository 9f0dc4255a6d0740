"""The runtime: a street of pedestrians, each in ``physics`` or ``kinematic`` mode, stepped at 30 Hz.

``Simulation`` holds any number of pedestrians; ``add`` / ``update`` / ``remove`` work at any time,
``step()`` advances one control frame and ``states()`` reads every pedestrian out.

* **physics**: the trained policy drives the pedestrian's own MuJoCo humanoid (one ``MjData`` per
  pedestrian, models shared per body shape; pedestrians do not collide with each other). Policy
  inference is batched over all physics pedestrians; ``mj_step`` runs in a thread pool (MuJoCo
  releases the GIL). Control is ``env.control``'s, exactly as in training.
* **kinematic**: the planner's reference is played directly (no physics): the cheap level of detail,
  and the fallback when no policy is given — said loudly through ``logging`` and in every state.

**Gated assist.** A physics pedestrian runs with the capped pelvis wrench its policy file records
(``Policy.assist``; ``env.control.assist_wrench``), the way games keep physical characters up with
capped drives. The assist lets go at once — within the control frame — when the body touches a
vehicle or takes an external impulse above ``assist_release_impulse`` (``push``), and stays off
until the body has been undisturbed and upright for ``assist_rearm_s``: meanwhile it moves under pure
physics, and a fall is a real fall. Every state reports the wrench (force, torque, share of body
weight, the pedestrian's peak and duty so far) and whether it was released.

A fallen physics pedestrian (a non-foot body near the ground, the training termination's test) is
flagged, left to fall for ``recover_after`` seconds, then re-initialised on its path from the
planner's pose and flagged ``recovering`` for a second. Switching modes is seamless: kinematic →
physics starts the simulation from the displayed reference pose and velocities; physics →
kinematic (and any re-plan of a kinematic pedestrian) blends from the last shown pose to the
reference over ``BLEND_S``. Everything is deterministic for a given seed and input sequence.
"""

from __future__ import annotations

import copy
import enum
import logging
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import mujoco
import numpy as np
import torch

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env import control
from pacer_plus_core.env.observations import BodyState, compute_observations, previous_poses
from pacer_plus_core.env.pedestrian_env import EnvConfig
from pacer_plus_core.env.references import ReferencePool, pool_from_plans
from pacer_plus_core.env.rewards import FALL_BODIES, TerminationConfig
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.planner import PlanResult, plan
from pacer_plus_core.terrain import Terrain, make_terrain
from pacer_plus_core.trajectory import Trajectory

log = logging.getLogger("pacer_plus.runtime")

BLEND_S = 0.5
"""Seconds over which a kinematic pedestrian's offset from its last shown pose to a new reference decays."""
NO_POLICY = "no policy loaded: physics pedestrians run KINEMATIC (planner playback, no physics)"
ASSIST_RELEASE_IMPULSE = 15.0
"""External impulse (N·s) above which the assist lets go: about a 0.2 m/s change of a 70 kg body's
speed, far below a car's hit and above the pushes a walking pedestrian shrugs off."""
ASSIST_REARM_S = 1.0
"""Seconds undisturbed and upright after which a released assist takes hold again."""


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
class _Pedestrian:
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


PARALLEL_PLANS_MIN = 16
"""``add_many`` plans in worker processes from this many content-free pedestrians on."""


def _off_terrain_warning(terrain: Terrain, traj: Trajectory) -> str | None:
    at = traj.position(np.linspace(traj.times[0], traj.times[-1], max(2, int(traj.duration * 10) + 1)))
    off = ~terrain.contains(at)
    if not off.any():
        return None
    x, y = at[int(np.argmax(off))]  # beyond the border there is no ground: a physics body falls there, over and over
    return (f"path leaves the {' x '.join(f'{v:g}' for v in terrain.size)} m terrain at ({x:.1f}, {y:.1f}) m; "
            "beyond its border there is no ground")  # fmt: skip


def _plan_plain(traj: Trajectory, parts, terrain: Terrain) -> tuple[PlanResult, list[str]]:
    """The plan of a pedestrian without content (a worker process's job in ``add_many``)."""
    warning = _off_terrain_warning(terrain, traj)
    result = plan(traj, content=None, part=parts, content_start=None, height_fn=terrain, duration=None)
    return result, [warning] if warning else []


def _same_path(a: Trajectory, b: Trajectory) -> bool:
    """Whether two trajectories have the same times and points (exactly)."""
    return a.times.shape == b.times.shape and np.array_equal(a.times, b.times) and np.array_equal(a.points, b.points)


class Simulation:
    """Pedestrians on one terrain, stepped together at 30 Hz (see the module docstring).

    Args:
        terrain: the ground (a ``Terrain`` or a ``TerrainKind`` name); flat by default.
        policy: a ``Policy`` (or a path to a policy file) for physics mode; None → kinematic only.
        threads: worker threads for the physics.
        recover_after: seconds a fallen pedestrian lies before it is re-initialised on its path.
        seed: seed of everything random in the runtime (kept for reproducible extensions; the
            physics and the deterministic policy are not random).
        vehicle_slots: kinematic car boxes in each physics pedestrian's world; ``set_vehicles``
            places the nearest ones around each pedestrian, and contacts are counted.
        assist_release_impulse: an external impulse above this (N·s, ``push``) releases the assist;
            a vehicle contact always does.
        assist_rearm_s: seconds undisturbed and upright before a released assist holds again.
    """

    def __init__(self, terrain: Terrain | str = "flat", policy=None, threads: int = 2, recover_after: float = 1.0,
                 seed: int = 0, vehicle_slots: int = 0, assist_release_impulse: float = ASSIST_RELEASE_IMPULSE,
                 assist_rearm_s: float = ASSIST_REARM_S) -> None:  # fmt: skip
        from pacer_plus_core.policy import Policy

        self.terrain = make_terrain(terrain, seed=seed) if isinstance(terrain, str) else terrain
        self.policy = Policy(policy) if isinstance(policy, str) or hasattr(policy, "__fspath__") else policy
        self.env_cfg = EnvConfig(**self.policy.env_overrides()) if self.policy is not None else EnvConfig()
        self.termination = TerminationConfig()
        self.recover_after = recover_after
        if not (assist_release_impulse > 0.0 and assist_rearm_s >= 0.0):
            raise ValueError(f"assist_release_impulse must be > 0 N·s and assist_rearm_s >= 0 s, got "
                             f"{assist_release_impulse!r}, {assist_rearm_s!r}")  # fmt: skip
        self.assist_release_impulse = float(assist_release_impulse)
        self.assist_rearm_s = float(assist_rearm_s)
        self.falls = 0
        """Falls of physics pedestrians so far (those removed since included)."""
        self.assist_releases = 0
        """Times an assist let go (vehicle contacts and impulses) so far."""
        self.assist_tally = control.AssistTally()
        """The assist's force over every physics pedestrian-frame so far (``assist_figures``)."""
        self.vehicle_slots = vehicle_slots
        self._vehicles = np.zeros((0, 7))  # x, y, yaw, length, width, height, ground z
        self.vehicle_contacts = 0
        """Contact onsets between a car box and a physics pedestrian so far."""
        self.seed = seed
        self.tick = 0
        self.pedestrians: dict[str, _Pedestrian] = {}
        self._models: dict[BodyParams, tuple[mujoco.MjModel, np.ndarray, np.ndarray, np.ndarray]] = {}
        self._models_weight: dict[BodyParams, float] = {}
        self._planner_pool: ThreadPoolExecutor | None = None  # background re-plans (request_path)
        self._pending: dict[str, tuple] = {}  # pid -> (tick requested, trajectory, future): the newest request
        self._pool = ThreadPoolExecutor(max_workers=max(1, threads)) if threads > 1 else None
        self.threads = max(1, threads)
        # inference batches are small (one row per physics pedestrian): one torch thread is 2-3x faster
        # than two competing with the physics threads for the same cores (docs/performance.md)
        torch.set_num_threads(1)
        self.timing = {"planner": 0.0, "observations": 0.0, "inference": 0.0, "physics": 0.0, "kinematic": 0.0}
        if self.policy is None:
            log.warning(NO_POLICY)

    @property
    def time(self) -> float:
        """Simulation time (s)."""
        return self.tick / cv.CONTROL_HZ

    # -- pedestrians ------------------------------------------------------------------------------
    def add(self, pid: str, trajectory: Trajectory, *, body: BodyParams | None = None,
            content: str | MotionClip | None = None, parts: str | tuple[str, ...] | None = None,
            start_time: float | None = None, mode: Mode | str = Mode.PHYSICS,
            content_start: float | None = None, _planned: tuple | None = None) -> None:  # fmt: skip
        """Add (or replace) a pedestrian; it appears at ``start_time`` (default: now).

        Trajectory times count from ``start_time``; the content starts ``content_start`` seconds
        along the path (default 0.5 s after its first point).

        Content that cannot be resolved or composited is dropped with a logged warning (kept in the
        pedestrian's ``warnings``); the pedestrian walks its path without it.
        """
        pid = str(pid)
        if not pid or any(c in pid for c in " /"):
            raise ValueError(f"pedestrian id {pid!r}: must be non-empty without spaces or '/'")
        start = self.time if start_time is None else float(start_time)
        if not np.isfinite(start):
            raise ValueError(f"pedestrian {pid}: start time must be finite")
        p = _Pedestrian(pid, Mode(mode), body or BodyParams(), trajectory, content, parts, start)
        if _planned is None:
            self._plan(p, trajectory, offset_tick=round(start * cv.CONTROL_HZ), content_start=content_start)
        else:  # planned by add_many
            result, warnings = _planned
            for w in warnings:
                self._warn(p, w)
            self._apply_plan(p, result, round(start * cv.CONTROL_HZ))
        self.pedestrians[pid] = p
        if start <= self.time + 1e-9:
            self._activate(p)

    def add_many(self, entries: list[dict], processes: int | None = None) -> None:
        """Add several pedestrians, as ``add(**entry)`` for each in order, planning in parallel.

        Pedestrians without content are planned in ``processes`` worker processes (default: one per
        core) when there are at least ``PARALLEL_PLANS_MIN`` of them: planning is Python, so threads
        would share one core. The plans are the same as ``add``'s (the planner is deterministic).
        """
        import multiprocessing
        import os
        import time as _time
        from concurrent.futures import ProcessPoolExecutor

        plain = [e for e in entries if e.get("content") is None]
        procs = processes or os.cpu_count() or 1
        if procs < 2 or len(plain) < PARALLEL_PLANS_MIN:
            for e in entries:
                self.add(**e)
            return
        t0 = _time.perf_counter()
        # fork: the workers inherit the loaded modules (a fresh interpreter would import torch again)
        with ProcessPoolExecutor(procs, mp_context=multiprocessing.get_context("fork")) as pool:
            plans = list(pool.map(_plan_plain, [e["trajectory"] for e in plain], [e.get("parts") for e in plain],
                                  [self.terrain] * len(plain), chunksize=max(1, len(plain) // (4 * procs))))
        self.timing["planner"] += _time.perf_counter() - t0
        ready = {id(e): r for e, r in zip(plain, plans, strict=True)}
        for e in entries:
            self.add(**e, _planned=ready.get(id(e)))

    def update(self, pid: str, *, trajectory: Trajectory | None = None, content: str | MotionClip | None = None,
               parts: str | tuple[str, ...] | None = None, mode: Mode | str | None = None,
               clear_content: bool = False) -> None:  # fmt: skip
        """Change a pedestrian's path, content, parts or mode from now on (re-planned, no pop)."""
        p = self._get(pid)
        if trajectory is not None:  # the newest path wins over one still planning in the background
            self._pending.pop(p.pid, None)
        replan = trajectory is not None or content is not None or parts is not None or clear_content
        if content is not None or clear_content:
            p.content = content
        if parts is not None:
            p.parts = parts
        if replan:
            shown = (p.pos.copy(), p.rot.copy(), p.hinge.copy())
            if trajectory is not None:  # a new path: its times count from now
                p.trajectory = trajectory
                self._plan(p, trajectory, offset_tick=self.tick)
            else:  # same path and clock, new content from now (the planner is deterministic: no jump)
                tau = (self.tick - p.offset_tick) / cv.CONTROL_HZ
                self._plan(p, p.trajectory, offset_tick=p.offset_tick, content_start=tau + 0.5)
            if p.active and not self._physics(p):
                self._start_blend(p, shown)
        if mode is not None and Mode(mode) is not p.mode:
            self._switch(p, Mode(mode))

    def remove(self, pid: str) -> None:
        """Drop a pedestrian (unknown ids are ignored; a re-plan still running for it is dropped)."""
        self.pedestrians.pop(str(pid), None)
        self._pending.pop(str(pid), None)

    def push(self, pid: str, impulse) -> None:
        """Push a physics pedestrian's pelvis with ``impulse`` (N·s, world frame) over the next frame.

        Above ``assist_release_impulse`` the assist lets go before the push lands. A kinematic
        pedestrian ignores pushes.
        """
        p = self._get(pid)
        impulse = np.asarray(impulse, dtype=np.float64).reshape(-1)
        if impulse.shape != (3,) or not np.all(np.isfinite(impulse)):
            raise ValueError(f"pedestrian {pid}: impulse must be 3 finite numbers (N·s), got {impulse.tolist()}")
        if not self._physics(p):
            return
        p.impulse = impulse if p.impulse is None else p.impulse + impulse
        if float(np.linalg.norm(p.impulse)) > self.assist_release_impulse:
            self._release(p, "an impulse")

    def _release(self, p: _Pedestrian, why: str) -> None:
        """Let go of ``p``'s assist now (it stays off until ``assist_rearm_s`` after the last disturbance)."""
        p.disturbed_at = self.time
        if p.released_at is None and self.policy is not None and self.policy.assist > 0.0:
            p.released_at = self.time
            self.assist_releases += 1
            log.info("pedestrian %s: assist released at t=%.2f s (%s)", p.pid, self.time, why)

    def _get(self, pid: str) -> _Pedestrian:
        try:
            return self.pedestrians[str(pid)]
        except KeyError:
            raise KeyError(f"no pedestrian {pid!r}; known: {', '.join(sorted(self.pedestrians)) or 'none'}") from None

    def model_of(self, pid: str) -> mujoco.MjModel:
        """The MuJoCo scene model of a pedestrian's body (for rendering its poses)."""
        return self._model(self._get(pid).body)[0]

    def mode_of(self, pid: str) -> Mode:
        """The mode a pedestrian is animated in now (kinematic when physics lacks a policy)."""
        return Mode.PHYSICS if self._physics(self._get(pid)) else Mode.KINEMATIC

    def _model(self, body: BodyParams):
        if body not in self._models:
            model = scene_model(design_body(body), self.terrain, vehicles=self.vehicle_slots,
                                physics=self.env_cfg.physics)
            lo, hi = model.actuator_ctrlrange[:, 0].copy(), model.actuator_ctrlrange[:, 1].copy()
            self._models[body] = (model, lo, hi, control.kd_over_kp(model))
        return self._models[body]

    def _plan(self, p: _Pedestrian, traj: Trajectory, offset_tick: int, content_start: float | None = None) -> None:
        """Plan ``traj`` for ``p``; trajectory time 0 is at ``offset_tick``; content from ``content_start``."""
        result, warnings = self._compute_plan(p, traj, content_start)
        for w in warnings:
            self._warn(p, w)
        self._apply_plan(p, result, offset_tick)

    def _compute_plan(self, p: _Pedestrian, traj: Trajectory,
                      content_start: float | None = None) -> tuple[PlanResult, list[str]]:  # fmt: skip
        """The plan of ``traj`` with ``p``'s content, and the warnings met; changes nothing (thread-safe)."""
        import time as _time

        t0 = _time.perf_counter()
        if p.content is None:
            out = _plan_plain(traj, p.parts, self.terrain)
            self.timing["planner"] += _time.perf_counter() - t0
            return out
        warning = _off_terrain_warning(self.terrain, traj)
        warnings = [warning] if warning else []
        clip, part = None, None
        try:
            clip, part = self._resolve(p.content)
        except (ValueError, OSError) as exc:
            warnings.append(f"content {p.content!r} dropped ({exc})")
        part = p.parts or part
        begin = float(traj.times[0]) + 0.5 if content_start is None else content_start
        duration = None  # the planner's default: the trajectory plus 1 s
        if clip is not None:  # long enough for the content (a standing pedestrian's path lasts 0 s)
            duration = max(float(traj.duration) + 1.0, begin - float(traj.times[0]) + clip.duration + 1.0)
        try:
            result = plan(traj, content=clip, part=part, content_start=begin if clip is not None else None,
                          height_fn=self.terrain, duration=duration)  # fmt: skip
        except ValueError as exc:
            if clip is None:
                raise
            warnings.append(f"content {p.content!r} dropped ({exc})")
            result = plan(traj, height_fn=self.terrain)
        self.timing["planner"] += _time.perf_counter() - t0
        return result, warnings

    def _apply_plan(self, p: _Pedestrian, result: PlanResult, offset_tick: int) -> None:
        p.result = result
        p.pool = pool_from_plans([result])
        p.offset_tick = offset_tick
        p.plan_start_tick = offset_tick + round(float(result.start_time) * cv.CONTROL_HZ)

    # -- re-planning off the loop -------------------------------------------------------------------
    def request_path(self, pid: str, trajectory: Trajectory) -> bool:
        """Move a pedestrian onto a new path without stalling ``step``: planned in a background thread.

        The pedestrian keeps following its current plan until the new one is ready (applied at the
        start of the next ``step`` after it is done; a kinematic body blends in as ``update`` does,
        trajectory times counting from this call). The newest request wins: one still planning
        when a newer one arrives is dropped when it finishes. A path identical to the one
        followed or last requested (same times and points) costs nothing.

        Returns:
            Whether a plan was started (False for an identical path).
        """
        p = self._get(pid)
        last = self._pending[p.pid][1] if p.pid in self._pending else p.trajectory
        if _same_path(last, trajectory):
            return False
        if self._planner_pool is None:
            self._planner_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pacer-plan")
        self._pending[p.pid] = (self.tick, trajectory, self._planner_pool.submit(self._compute_plan, p, trajectory))
        return True

    def _collect_plans(self) -> None:
        """Apply the background plans that are done (only each pedestrian's newest request)."""
        for pid, (tick, traj, fut) in list(self._pending.items()):
            if not fut.done():
                continue
            del self._pending[pid]
            p = self.pedestrians.get(pid)
            if p is None:  # removed meanwhile
                continue
            try:
                result, warnings = fut.result()
            except ValueError as exc:
                self._warn(p, f"path dropped ({exc})")
                continue
            for w in warnings:
                self._warn(p, w)
            shown = (p.pos.copy(), p.rot.copy(), p.hinge.copy())
            p.trajectory = traj
            self._apply_plan(p, result, offset_tick=tick)
            if p.active and not self._physics(p):
                self._start_blend(p, shown)

    @staticmethod
    def _warn(p: _Pedestrian, text: str) -> None:
        msg = f"pedestrian {p.pid}: {text}"
        log.warning(msg)
        p.warnings.append(msg)

    @staticmethod
    def _resolve(content: str | MotionClip) -> tuple[MotionClip, str | None]:
        if isinstance(content, MotionClip):
            return content, None
        from pacer_plus_core.motion.io import resolve_content

        clip, part = resolve_content(content)
        return clip, (part.value if part is not None else None)

    def _frame(self, p: _Pedestrian, tick: int | None = None) -> int:
        k = (self.tick if tick is None else tick) - p.plan_start_tick
        return min(max(k, 0), len(p.pool.hinge) - 2)

    # -- activation, modes, recovery ----------------------------------------------------------------
    def _physics(self, p: _Pedestrian) -> bool:
        return p.mode is Mode.PHYSICS and self.policy is not None

    def _activate(self, p: _Pedestrian) -> None:
        p.active = True
        f = self._frame(p)
        p.pos, p.rot = p.pool.body.pos[f].copy(), p.pool.body.rot[f].copy()
        p.hinge, p.hinge_vel = p.pool.hinge[f].copy(), p.pool.hinge_vel[f].copy()
        self._start_from_reference_velocities(p, f)
        if self._physics(p):
            self._init_physics(p, f)

    @staticmethod
    def _start_from_reference_velocities(p: _Pedestrian, f: int) -> None:
        """Previous poses that make the first finite-difference velocities the reference's at ``f``.

        The training environment's reset starts the same way (``observations.previous_poses``).
        """
        p.prev_pos, p.prev_rot = previous_poses(p.pos, p.rot, p.pool.body.vel[f], p.pool.body.angvel[f])

    def _init_physics(self, p: _Pedestrian, f: int) -> None:
        shared, lo, hi, _ = self._model(p.body)
        if p.model is None:  # vehicle boxes are resized per pedestrian world, so those worlds get a copy
            p.model = copy.copy(shared) if self.vehicle_slots else shared
        model = p.model
        d = p.data or mujoco.MjData(model)
        mujoco.mj_resetData(model, d)
        qpos, qvel = control.reference_qpos_qvel(p.pool, np.array([f]), lo, hi)
        d.qpos[:], d.qvel[:] = qpos[0], qvel[0]
        d.ctrl[:] = qpos[0, 7:]
        mujoco.mj_forward(model, d)
        p.data = d
        p.pos, p.rot = d.xpos[1 : 1 + cv.NUM_BODIES].copy(), d.xquat[1 : 1 + cv.NUM_BODIES].copy()

    def _start_blend(self, p: _Pedestrian, shown: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Blend from the ``shown`` (pos, rot, hinge) into the reference over ``BLEND_S``."""
        f = self._frame(p)
        b = p.pool.body
        d_rot = rot.quat_mul(shown[1], rot.quat_conjugate(b.rot[f]))
        p.blend = (shown[0] - b.pos[f], d_rot, shown[2] - p.pool.hinge[f], self.tick)

    def _switch(self, p: _Pedestrian, mode: Mode) -> None:
        p.mode = mode
        if not p.active:
            return
        if mode is Mode.PHYSICS and self.policy is not None:
            f = self._frame(p)
            self._init_physics(p, f)  # from the reference pose being shown
            p.pos, p.rot = p.pool.body.pos[f].copy(), p.pool.body.rot[f].copy()
        elif mode is Mode.KINEMATIC:
            self._start_blend(p, (p.pos.copy(), p.rot.copy(), p.hinge.copy()))
            p.data = p.model = None
            p.fallen_at = p.released_at = None

    # -- stepping ---------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every pedestrian by one 30 Hz frame."""
        import time as _time

        if self._pending:
            self._collect_plans()
        self.tick += 1
        for p in self.pedestrians.values():
            if not p.active and p.start_time <= self.time + 1e-9:
                self._activate(p)
        active = [p for p in self.pedestrians.values() if p.active]
        phys = [p for p in active if self._physics(p)]
        if phys:
            self._step_physics(phys)
        t0 = _time.perf_counter()
        for p in active:
            if not self._physics(p):
                self._step_kinematic(p)
        self.timing["kinematic"] += _time.perf_counter() - t0

    def _step_kinematic(self, p: _Pedestrian) -> None:
        f = self._frame(p)
        p.prev_pos, p.prev_rot = p.pos, p.rot
        pos, quat, hinge = p.pool.body.pos[f], p.pool.body.rot[f], p.pool.hinge[f]
        p.hinge_vel = p.pool.hinge_vel[f]
        if p.blend is not None:  # decay the offset from the last shown pose (inertialisation-like)
            d_pos, d_rot, d_hinge, start = p.blend
            w = (self.tick - start) / (BLEND_S * cv.CONTROL_HZ)
            if w >= 1.0:
                p.blend = None
            else:
                keep = 0.5 + 0.5 * np.cos(np.pi * w)  # 1 → 0, smooth at both ends
                pos = pos + keep * d_pos
                ident = np.tile([1.0, 0.0, 0.0, 0.0], (cv.NUM_BODIES, 1))
                quat = rot.quat_mul(rot.quat_slerp(ident, d_rot, np.full(cv.NUM_BODIES, keep)), quat)
                hinge = hinge + keep * d_hinge
        p.pos, p.rot, p.hinge = pos, quat, hinge  # views of the plan (read-only use) unless blended
        p.assist_force = p.assist_torque = 0.0

    def _step_physics(self, peds: list[_Pedestrian]) -> None:
        import time as _time

        t0 = _time.perf_counter()
        cfg = self.env_cfg
        frames = [self._frame(p, self.tick - 1) for p in peds]  # the frame each pedestrian is at
        pos = np.stack([p.pos for p in peds])
        quat = np.stack([p.rot for p in peds])
        prev_pos = np.stack([p.prev_pos for p in peds])
        prev_rot = np.stack([p.prev_rot for p in peds])
        dt = cv.CONTROL_DT
        sim = BodyState(pos, quat, (pos - prev_pos) / dt, rot.angular_velocity(prev_rot, quat, dt))
        goals = [self._frame(p, self.tick - 1 + cfg.goal_lookahead) for p in peds]  # the motion goal observed
        refs = [p.pool.state(np.array([f])) for p, f in zip(peds, goals, strict=True)]
        ref = BodyState(*(np.concatenate([getattr(r, k) for r in refs]) for k in ("pos", "rot", "vel", "angvel")))
        mask = np.stack([p.pool.content_mask[f] for p, f in zip(peds, frames, strict=True)])
        future = np.stack([p.pool.traj_future[f] for p, f in zip(peds, frames, strict=True)])
        preview = None
        if cfg.ref_preview:  # the reference ahead, held at each plan's last frame as in training
            ahead = [p.pool.preview(np.array([f]), cfg.ref_preview) for p, f in zip(peds, frames, strict=True)]
            preview = (np.concatenate([a[0] for a in ahead]), np.concatenate([a[1] for a in ahead]))
        obs = compute_observations(sim, ref, mask, future, self.terrain, ref if self.policy.with_prior else None,
                                   preview)  # fmt: skip
        t1 = _time.perf_counter()
        actions = np.clip(self.policy(obs), -1.0, 1.0)
        t2 = _time.perf_counter()
        f1 = [f + 1 for f in frames]
        fc = f1 if cfg.feedforward else frames
        hinge = np.stack([p.pool.hinge[f] for p, f in zip(peds, fc, strict=True)])
        hinge_vel = np.stack([p.pool.hinge_vel[f] for p, f in zip(peds, fc, strict=True)])
        models = [self._model(p.body) for p in peds]
        lo, hi = np.stack([m[1] for m in models]), np.stack([m[2] for m in models])
        ratio = np.stack([m[3] for m in models])
        ctrl = control.pd_targets(actions, hinge, hinge_vel, ratio, cfg.action_scale, cfg.residual_actions,
                                  cfg.feedforward, lo, hi)  # fmt: skip
        assist = self.policy.assist
        if self.vehicle_slots:  # a car about to touch a body releases its assist before this frame's physics
            self._place_vehicles(peds)
            self._release_on_contact(peds)
        helped = np.array([p.fallen_at is None and p.released_at is None for p in peds])
        helped &= assist > 0.0
        if helped.any():
            datas = [p.data for p in peds]
            qvel = np.stack([d.qvel[:6] for d in datas])
            quat = np.stack([d.xquat[1] for d in datas])
            refs1 = [p.pool.body for p in peds]
            force, torque = control.assist_wrench(
                assist, cfg, np.stack([d.xpos[1] for d in datas]), qvel[:, :3], quat,
                rot.quat_apply(quat, qvel[:, 3:6]), np.stack([b.pos[f, 0] for b, f in zip(refs1, f1, strict=True)]),
                np.stack([b.vel[f, 0] for b, f in zip(refs1, f1, strict=True)]),
                np.stack([b.rot[f, 0] for b, f in zip(refs1, f1, strict=True)]),
                np.stack([b.angvel[f, 0] for b, f in zip(refs1, f1, strict=True)]))  # fmt: skip
            force[~helped] = 0.0
            torque[~helped] = 0.0
        else:
            force = torque = np.zeros((len(peds), 3))
        force_norm, torque_norm = np.linalg.norm(force, axis=1), np.linalg.norm(torque, axis=1)
        weights = np.array([self._weight(p) for p in peds])
        for i, p in enumerate(peds):
            d = p.data
            d.ctrl[:] = ctrl[i]
            push = np.zeros(3) if p.impulse is None else p.impulse / cv.CONTROL_DT
            p.impulse = None
            d.xfrc_applied[1, :3], d.xfrc_applied[1, 3:] = force[i] + push, torque[i]
            p.assist_force, p.assist_torque = float(force_norm[i]), float(torque_norm[i])
            p.assist_peak = max(p.assist_peak, p.assist_force)
            p.assist_frames += 1
            p.assist_busy += int(p.assist_force > control.ASSIST_DUTY_BW * weights[i])
        self.assist_tally.add(force_norm, weights)
        t3 = _time.perf_counter()
        self._run_physics(peds)
        if self.vehicle_slots:
            self._count_contacts(peds)
        t4 = _time.perf_counter()
        now = self.time
        for p in peds:
            d = p.data
            p.prev_pos, p.prev_rot = p.pos, p.rot
            p.pos, p.rot = d.xpos[1 : 1 + cv.NUM_BODIES].copy(), d.xquat[1 : 1 + cv.NUM_BODIES].copy()
            p.hinge, p.hinge_vel = d.qpos[7:].copy(), d.qvel[6:].copy()
        pos = np.stack([p.pos for p in peds])
        height = pos[..., 2] - self.terrain.height_at(pos[..., :2])
        tc = self.termination
        down = np.any(height[:, list(FALL_BODIES)] < tc.fall_height, axis=1) | (height[:, 0] < tc.min_pelvis_height)
        for i, p in enumerate(peds):
            if p.recovered_at is not None and now - p.recovered_at >= 1.0:
                p.recovered_at = None
            if p.fallen_at is None:
                if down[i]:
                    p.fallen_at, p.falls = now, p.falls + 1
                    self.falls += 1
                    log.info("pedestrian %s fell at t=%.2f s", p.pid, now)
            elif now - p.fallen_at >= self.recover_after:
                f = self._frame(p)
                self._init_physics(p, f)
                self._start_from_reference_velocities(p, f)
                p.fallen_at, p.recovered_at, p.released_at = None, now, None
            if (p.released_at is not None and p.fallen_at is None and not p.vehicle_contact
                    and now - p.disturbed_at >= self.assist_rearm_s):  # undisturbed and upright again
                p.released_at = None
        self.timing["observations"] += (t1 - t0) + (t3 - t2) + (_time.perf_counter() - t4)
        self.timing["inference"] += t2 - t1
        self.timing["physics"] += t4 - t3

    def set_vehicles(self, boxes: np.ndarray) -> None:
        """Cars near the physics pedestrians, in the world frame.

        Args:
            boxes: ``(V, 3)`` centre x, y and yaw (rad), or ``(V, 6)`` with the length, width and
                height of each (m; ``env.scene.VEHICLE_SIZE`` when not given).
        """
        from pacer_plus_core.env.scene import VEHICLE_SIZE

        boxes = np.asarray(boxes, dtype=np.float64)
        boxes = boxes.reshape(-1, boxes.shape[-1] if boxes.ndim > 1 and boxes.size else 3)
        if boxes.shape[1] == 3:
            boxes = np.column_stack([boxes, np.tile(VEHICLE_SIZE, (len(boxes), 1))])
        if boxes.shape[1] != 6 or not np.all(np.isfinite(boxes)) or np.any(boxes[:, 3:] <= 0):
            raise ValueError(f"vehicle boxes must be finite (V, 3) or (V, 6) with positive sizes, got {boxes.shape}")
        ground = self.terrain.height_at(boxes[:, :2]) if len(boxes) else np.zeros(0)
        self._vehicles = np.column_stack([boxes, ground])

    def _place_vehicles(self, peds: list[_Pedestrian]) -> None:
        from pacer_plus_core.env.scene import PARKED, VEHICLE_CLEARANCE

        v = self._vehicles
        for p in peds:
            d, m = p.data, p.model
            d.mocap_pos[:] = PARKED
            if not len(v):
                continue
            dist = np.linalg.norm(v[:, :2] - p.pos[0, :2], axis=1)
            near = np.argsort(dist)[: self.vehicle_slots]
            near = near[dist[near] < 25.0]
            half = v[near, 3:6] / 2
            d.mocap_pos[: len(near)] = np.column_stack([v[near, :2], v[near, 6] + VEHICLE_CLEARANCE + half[:, 2]])
            d.mocap_quat[: len(near)] = rot.quat_from_heading(v[near, 2])
            gids = m.body_geomadr[m.body_mocapid >= 0][np.argsort(m.body_mocapid[m.body_mocapid >= 0])][: len(near)]
            m.geom_size[gids] = half
            m.geom_aabb[gids, 3:] = half
            m.geom_rbound[gids] = np.linalg.norm(half, axis=1)

    @staticmethod
    def _touches_vehicle(p: _Pedestrian) -> bool:
        """Whether a car box touches (or is within contact margin of) the body in ``p``'s world now."""
        model, d = p.model, p.data
        geoms = d.contact.geom[: d.ncon]
        bodies = model.geom_bodyid[geoms] if len(geoms) else np.zeros((0, 2), dtype=int)
        car = bodies > cv.NUM_BODIES
        return bool(np.any(car.any(axis=1) & ~car.all(axis=1) & (bodies > 0).all(axis=1)))

    def _release_on_contact(self, peds: list[_Pedestrian]) -> None:
        """Before a frame's physics: collide the placed cars with each body and let go where they touch."""
        for p in peds:
            mujoco.mj_kinematics(p.model, p.data)  # the cars were just moved
            mujoco.mj_collision(p.model, p.data)
            p.touched = self._touches_vehicle(p)
            if p.touched:
                self._release(p, "vehicle contact")

    def _count_contacts(self, peds: list[_Pedestrian]) -> None:
        for p in peds:
            hit = p.touched or self._touches_vehicle(p)  # before or after this frame's physics
            p.touched = False
            if hit:
                self._release(p, "vehicle contact")
                if not p.vehicle_contact:
                    self.vehicle_contacts += 1
                    log.info("pedestrian %s hit by a vehicle at t=%.2f s", p.pid, self.time)
            p.vehicle_contact = hit

    def _weight(self, p: _Pedestrian) -> float:
        """Body weight of ``p`` (N)."""
        if p.body not in self._models_weight:
            self._models_weight[p.body] = design_body(p.body).total_mass * -cv.GRAVITY[2]
        return self._models_weight[p.body]

    def _run_physics(self, peds: list[_Pedestrian]) -> None:
        substeps = self.env_cfg.physics.substeps  # the physics the policy was trained with

        def run(chunk):
            for p in chunk:
                mujoco.mj_step(p.model, p.data, nstep=substeps)
                # mj_step leaves xpos / xquat at the last substep's start; the policy was trained on
                # the poses of the state reached (the training batch steps to mjSTAGE_VEL)
                mujoco.mj_kinematics(p.model, p.data)

        if self._pool is None or len(peds) < 2 * self.threads:
            run(peds)
            return
        chunks = [peds[i :: self.threads] for i in range(self.threads)]
        list(self._pool.map(run, chunks))

    # -- reading out --------------------------------------------------------------------------------
    def assist_figures(self) -> dict:
        """The assist over every physics pedestrian-frame so far, its releases and its scale.

        Keys: ``env.control.AssistTally.figures``'s (None without physics frames),
        ``assist_releases`` and ``assist`` (the policy's scale; None without a policy).
        """
        scale = None if self.policy is None else float(self.policy.assist)
        return {**self.assist_tally.figures(), "assist_releases": self.assist_releases, "assist": scale}

    def states(self) -> list[PedestrianState]:
        """Every active pedestrian's state now (computed in one batch)."""
        peds = [p for p in self.pedestrians.values() if p.active]
        if not peds:
            return []
        frames = [self._frame(p) for p in peds]
        pos, rot_now = np.stack([p.pos for p in peds]), np.stack([p.rot[0] for p in peds])
        prev_root, prev_rot = np.stack([p.prev_pos[0] for p in peds]), np.stack([p.prev_rot[0] for p in peds])
        ref_pos = np.stack([p.pool.body.pos[f] for p, f in zip(peds, frames, strict=True)])
        traj_now = np.stack([p.pool.traj_now[f] for p, f in zip(peds, frames, strict=True)])
        vel = (pos[:, 0] - prev_root) / cv.CONTROL_DT
        angvel = rot.angular_velocity(prev_rot, rot_now, cv.CONTROL_DT)
        traj_err = np.linalg.norm(pos[:, 0, :2] - traj_now, axis=-1)
        track_err = np.linalg.norm(pos - ref_pos, axis=-1).mean(axis=1)
        out = []
        for i, p in enumerate(peds):
            physics = self._physics(p)
            warnings = tuple(p.warnings) + ((NO_POLICY,) if p.mode is Mode.PHYSICS and self.policy is None else ())
            out.append(PedestrianState(
                p.pid, Mode.PHYSICS if physics else Mode.KINEMATIC, p.pos, p.rot, p.hinge, p.hinge_vel, vel[i],
                angvel[i], p.fallen_at is not None, p.recovered_at is not None, p.falls, float(traj_err[i]),
                float(track_err[i]), p.assist_force if physics else 0.0, warnings,
                assist_torque=p.assist_torque if physics else 0.0,
                assist_force_bw=p.assist_force / self._weight(p) if physics else 0.0,
                assist_peak=p.assist_peak, assist_duty=p.assist_busy / max(p.assist_frames, 1),
                assist_released=p.released_at is not None, vehicle_contact=p.vehicle_contact))  # fmt: skip
        return out

    def close(self) -> None:
        """Stop the worker threads (a background plan still running is waited for and dropped)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._planner_pool is not None:
            self._planner_pool.shutdown(wait=True)
            self._planner_pool = None
        self._pending.clear()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
