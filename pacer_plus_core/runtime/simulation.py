"""The runtime: a street of pedestrians, each in ``physics`` or ``kinematic`` mode, stepped at 30 Hz.

``Simulation`` holds any number of pedestrians; ``add`` / ``update`` / ``remove`` work at any time.

* **physics**: the trained policy drives the pedestrian's own MuJoCo humanoid (one ``MjData`` per
  pedestrian, models shared per body shape; pedestrians do not collide with each other). Policy
  inference is batched over all physics pedestrians; ``mj_step`` runs in a thread pool (MuJoCo
  releases the GIL). Control is ``env.control``'s, exactly as in training.
* **kinematic**: the planner's reference is played directly (no physics): the cheap level of detail,
  and the fallback when no policy is given — said loudly through ``logging`` and in every state.

**Gated assist.** A physics pedestrian runs with the capped pelvis wrench its policy file records
(``Policy.assist``; ``env.control.assist_wrench``; stronger near a fall, ``boosted_scale``), the way
games keep physical characters up with capped drives. It lets go at once — within the control
frame — when the body touches a vehicle or takes an external impulse above ``assist_release_impulse``
(``push``), and stays off until the body has been undisturbed and upright for ``assist_rearm_s``:
meanwhile it moves under pure physics, and a fall is a real fall. Every state reports the wrench
(force, torque, share of body weight, the pedestrian's peak and duty so far) and whether it was released.

A fallen physics pedestrian (the training termination's test) is flagged, left to fall for
``recover_after`` seconds, then re-initialised on its path and flagged ``recovering`` for a second.
Mode switches and re-plans blend from the last shown pose (or reference) over ``BLEND_S``.
Deterministic for a seed and an input sequence.
"""

from __future__ import annotations

import logging
import os
import threading
import time as _time

import mujoco
import numpy as np
from threadpoolctl import threadpool_limits

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env import control
from pacer_plus_core.env.pedestrian_env import EnvConfig
from pacer_plus_core.env.references import blend_pool, pool_from_plans
from pacer_plus_core.env.rewards import TerminationConfig, fallen
from pacer_plus_core.humanoid.body import BodyParams
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.planner import PlanResult
from pacer_plus_core.policy import Policy
from pacer_plus_core.runtime import memory, planning
from pacer_plus_core.runtime.frame import assist_wrenches, observe
from pacer_plus_core.runtime.pedestrian import (
    NO_POLICY,
    Mode,
    Pedestrian,
    StateBatch,
    flag_falls,
    read_poses,
    read_states,
    set_inputs,
    start_blend,
    start_from_reference_velocities,
    step_kinematic,
)
from pacer_plus_core.runtime.requests import PlanRequests
from pacer_plus_core.runtime.vehicles import Vehicles
from pacer_plus_core.runtime.worlds import Worlds
from pacer_plus_core.terrain import Terrain, make_terrain
from pacer_plus_core.trajectory import TURN_IN_PLACE_S, Trajectory, turn_first

log = logging.getLogger("pacer_plus.runtime")

ASSIST_RELEASE_IMPULSE = 15.0
"""External impulse (N·s) above which the assist lets go: about a 0.2 m/s change of a 70 kg body's
speed, far below a car's hit and above the pushes a walking pedestrian shrugs off."""
ASSIST_REARM_S = 1.0
"""Seconds undisturbed and upright after which a released assist takes hold again."""


def env_config(policy: Policy | None) -> EnvConfig:
    """The environment settings a runtime runs ``policy`` with (as trained; the defaults without one)."""
    return EnvConfig(**policy.env_overrides()) if policy is not None else EnvConfig()


def assist_summary(tally: control.AssistTally, releases: int, policy: Policy | None) -> dict:
    """``Simulation.assist_figures``' keys from a tally, the release count and the policy's scales."""
    scale, boost = (None, None) if policy is None else (float(policy.assist), policy.assist_boost)
    return {**tally.figures(), "assist_releases": releases, "assist": scale, "assist_boost": boost}


class Simulation(PlanRequests):
    """Pedestrians on one terrain, stepped together at 30 Hz (see the module docstring).

    Args:
        terrain: the ground (a ``Terrain`` or a ``TerrainKind`` name); flat by default.
        policy: a ``Policy`` (or a path to a policy file) for physics mode; None → kinematic only.
        threads: worker threads for the physics.
        recover_after: seconds a fallen pedestrian lies before it is re-initialised on its path.
        seed: seed of everything random in the runtime (the physics and the policy are not random).
        vehicle_slots: car boxes in each physics pedestrian's world (``set_vehicles``; contacts counted).
        assist_release_impulse: an impulse above this (N·s, ``push``) releases the assist (a car always does).
        assist_rearm_s: seconds undisturbed and upright before a released assist holds again.
        turn_in_place_s: seconds per half turn a pedestrian given a new path turns on the spot (``turn_first``).
    """

    def __init__(self, terrain: Terrain | str = "flat", policy=None, threads: int = 2, recover_after: float = 1.0,
                 seed: int = 0, vehicle_slots: int = 0, assist_release_impulse: float = ASSIST_RELEASE_IMPULSE,
                 assist_rearm_s: float = ASSIST_REARM_S, turn_in_place_s: float = TURN_IN_PLACE_S) -> None:  # fmt: skip
        self.terrain = make_terrain(terrain, seed=seed) if isinstance(terrain, str) else terrain
        self.policy = Policy(policy) if isinstance(policy, str) or hasattr(policy, "__fspath__") else policy
        self.env_cfg = env_config(self.policy)
        self.termination = TerminationConfig()
        self.recover_after = recover_after
        if not (assist_release_impulse > 0.0 and assist_rearm_s >= 0.0):
            raise ValueError(f"assist_release_impulse must be > 0 N·s and assist_rearm_s >= 0 s, got "
                             f"{assist_release_impulse!r}, {assist_rearm_s!r}")  # fmt: skip
        self.assist_release_impulse = float(assist_release_impulse)
        self.assist_rearm_s = float(assist_rearm_s)
        if not turn_in_place_s >= 0.0:
            raise ValueError(f"turn_in_place_s must be >= 0 s, got {turn_in_place_s!r}")
        self.turn_in_place_s = float(turn_in_place_s)
        self.falls = 0
        """Falls of physics pedestrians so far (those removed since included)."""
        self.assist_releases = 0
        """Times an assist let go (vehicle contacts and impulses) so far."""
        self.assist_tally = control.AssistTally()
        """The assist's force over every physics pedestrian-frame so far (``assist_figures``)."""
        self.vehicle_slots = vehicle_slots
        self.vehicles = Vehicles(vehicle_slots, self.terrain, self._release)
        self.seed = seed
        self.tick = 0
        self.pedestrians: dict[str, Pedestrian] = {}
        self.worlds = Worlds(self.terrain, self.env_cfg.physics, vehicle_slots, threads)
        self.planner = planning.BackgroundPlanner(self.terrain)  # plans off the loop (runtime.requests)
        self._pending: dict = {}  # pid -> the newest PlanRequest (runtime.requests: off-loop plans)
        self._plan_lock = threading.Lock()
        # inference batches are small (one row per physics pedestrian): one BLAS thread is faster than
        # two competing with the physics threads for the same cores (docs/performance.md)
        threadpool_limits(1, user_api="blas")
        self.timing = {"planner": 0.0, "observations": 0.0, "inference": 0.0, "physics": 0.0, "kinematic": 0.0}
        if self.policy is None:
            log.warning(NO_POLICY)

    @property
    def vehicle_contacts(self) -> int:
        """Contact onsets between a car box and a physics pedestrian so far."""
        return self.vehicles.contacts

    @property
    def time(self) -> float:
        """Simulation time (s)."""
        return self.tick / cv.CONTROL_HZ

    def arrived(self, pid: str) -> bool:
        """Whether a pedestrian has walked all of its plan (path and tail) with no new path pending."""
        p = self._get(pid)
        return p.pid not in self._pending and self.tick - p.plan_start_tick >= len(p.pool.hinge) - 2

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
        self._check_new(pid, start_time)
        start = self.time if start_time is None else float(start_time)
        p = Pedestrian(pid, Mode(mode), body or BodyParams(), trajectory, content, parts, start)
        if _planned is None:
            self._plan(p, trajectory, offset_tick=round(start * cv.CONTROL_HZ), content_start=content_start)
        else:  # planned by add_many
            result, warnings, pool = _planned
            for w in warnings:
                self._warn(p, w)
            self._apply_plan(p, result, round(start * cv.CONTROL_HZ), pool=pool)
        self.pedestrians[pid] = p
        if start <= self.time + 1e-9:
            self._activate(p)

    @staticmethod
    def _check_new(pid: str, start_time: float | None) -> None:
        """``ValueError`` for an id or start time ``add`` refuses."""
        if not pid or any(c in pid for c in " /"):
            raise ValueError(f"pedestrian id {pid!r}: must be non-empty without spaces or '/'")
        if start_time is not None and not np.isfinite(float(start_time)):
            raise ValueError(f"pedestrian {pid}: start time must be finite")

    def add_many(self, entries: list[dict], processes: int | None = None) -> None:
        """Add several pedestrians, as ``add(**entry)`` for each in order, planning in parallel.

        Pedestrians without content are planned in ``processes`` worker processes (default: one per
        core) when there are at least ``planning.PARALLEL_PLANS_MIN`` of them: planning is Python, so
        threads would share one core. The plans are the same as ``add``'s (the planner is deterministic).
        """
        plain = [e for e in entries if e.get("content") is None]
        procs = processes or os.cpu_count() or 1
        if procs < 2 or len(plain) < planning.PARALLEL_PLANS_MIN:
            for e in entries:
                self.add(**e)
            return
        t0 = _time.perf_counter()
        plans = planning.plan_in_processes([e["trajectory"] for e in plain], self.terrain, procs)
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
                self._plan(p, self._turned(p, trajectory), offset_tick=self.tick, blend=True)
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

    def _release(self, p: Pedestrian, why: str) -> None:
        """Let go of ``p``'s assist now (it stays off until ``assist_rearm_s`` after the last disturbance)."""
        p.disturbed_at = self.time
        if p.released_at is None and self.policy is not None and self.policy.assist > 0.0:
            p.released_at = self.time
            self.assist_releases += 1
            log.info("pedestrian %s: assist released at t=%.2f s (%s)", p.pid, self.time, why)

    def _get(self, pid: str) -> Pedestrian:
        try:
            return self.pedestrians[str(pid)]
        except KeyError:
            raise KeyError(f"no pedestrian {pid!r}; known: {', '.join(sorted(self.pedestrians)) or 'none'}") from None

    def model_of(self, pid: str) -> mujoco.MjModel:
        """The MuJoCo scene model of a pedestrian's body (for rendering its poses)."""
        return self.worlds.model(self._get(pid).body)[0]

    def mode_of(self, pid: str) -> Mode:
        """The mode a pedestrian is animated in now (kinematic when physics lacks a policy)."""
        return Mode.PHYSICS if self._physics(self._get(pid)) else Mode.KINEMATIC

    def _plan(self, p: Pedestrian, traj: Trajectory, offset_tick: int, content_start: float | None = None,
              blend: bool = False) -> None:  # fmt: skip
        """Plan ``traj`` for ``p``; trajectory time 0 is at ``offset_tick``; content from ``content_start``."""
        t0 = _time.perf_counter()
        result, warnings = planning.plan_with_content(traj, p.content, p.parts, self.terrain, content_start)
        self.timing["planner"] += _time.perf_counter() - t0
        for w in warnings:
            self._warn(p, w)
        self._apply_plan(p, result, offset_tick, blend=blend)

    def _apply_plan(self, p: Pedestrian, result: PlanResult, offset_tick: int, blend: bool = False,
                    pool=None) -> None:  # fmt: skip
        """Make ``result`` ``p``'s plan.

        ``blend``: an active physics pedestrian's new reference blends in from its old one over
        ``BLEND_S`` (as the kinematic pose does, and the training pool's re-paths). ``pool``: the
        plan's reference pool made already (off the loop; blended here if need be), None: made here.
        """
        shown = None
        if blend and p.active and self._physics(p) and p.pool is not None:
            f = self._frame(p)
            shown = (p.pool.body.pos[f], p.pool.body.rot[f], p.pool.hinge[f])
        start_tick = offset_tick + round(float(result.start_time) * cv.CONTROL_HZ)
        p.result = result
        if pool is None:
            pool = pool_from_plans([result], blend=None if shown is None else (shown, self.tick - start_tick))
        elif shown is not None:
            blend_pool(pool, result, shown, self.tick - start_tick)
        p.pool = pool
        p.offset_tick = offset_tick
        p.plan_start_tick = start_tick

    def _turned(self, p: Pedestrian, traj: Trajectory) -> Trajectory:
        """A new path for ``p``: a pedestrian on its feet turns toward it first (``turn_first``)."""
        return turn_first(traj, float(rot.heading_angle(p.rot[0])), self.turn_in_place_s) if p.active else traj

    @staticmethod
    def _warn(p: Pedestrian, text: str) -> None:
        log.warning(msg := f"pedestrian {p.pid}: {text}")
        p.warnings.append(msg)

    def _frame(self, p: Pedestrian, tick: int | None = None) -> int:
        return self._frames([p], tick)[0]

    def _frames(self, peds: list[Pedestrian], tick: int | None = None) -> list[int]:
        """The plan frame each of ``peds`` is at ``tick`` (default now): one call a frame for a crowd."""
        tick = self.tick if tick is None else tick
        return [min(max(tick - p.plan_start_tick, 0), len(p.pool.hinge) - 2) for p in peds]

    # -- activation, modes, recovery ----------------------------------------------------------------
    def _physics(self, p: Pedestrian) -> bool:
        return self._physics_flags([p])[0]

    def _physics_flags(self, peds: list[Pedestrian]) -> list[bool]:
        """Whether each of ``peds`` is run by the policy (none is without one)."""
        if self.policy is None:
            return [False] * len(peds)
        return [p.mode is Mode.PHYSICS for p in peds]

    def _activate(self, p: Pedestrian) -> None:
        p.active = True
        f = self._frame(p)
        p.pos, p.rot = p.pool.body.pos[f].copy(), p.pool.body.rot[f].copy()
        p.hinge, p.hinge_vel = p.pool.hinge[f].copy(), p.pool.hinge_vel[f].copy()
        start_from_reference_velocities(p, f)
        if self._physics(p):
            self.worlds.init(p, f)

    def _start_blend(self, p: Pedestrian, shown: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        start_blend(p, shown, self._frame(p), self.tick)

    def _switch(self, p: Pedestrian, mode: Mode) -> None:
        p.mode = mode
        if not p.active:
            return
        if mode is Mode.PHYSICS and self.policy is not None:
            f = self._frame(p)
            self.worlds.init(p, f)  # from the reference pose being shown
            p.pos, p.rot = p.pool.body.pos[f].copy(), p.pool.body.rot[f].copy()
        elif mode is Mode.KINEMATIC:
            self._start_blend(p, (p.pos.copy(), p.rot.copy(), p.hinge.copy()))
            p.data = p.model = None
            p.fallen_at = p.released_at = None

    # -- stepping ---------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every pedestrian by one 30 Hz frame."""
        if self._pending:
            self._collect_plans()
        self.tick += 1
        if self.tick % memory.TRIM_EVERY_TICKS == 0:  # long runs hand freed heap back (runtime.memory)
            memory.trim()
        now = self.time + 1e-9
        for p in self.pedestrians.values():
            if not p.active and p.start_time <= now:
                self._activate(p)
        active = [p for p in self.pedestrians.values() if p.active]
        flags = self._physics_flags(active)
        phys = [p for p, ph in zip(active, flags, strict=True) if ph]
        kin = [p for p, ph in zip(active, flags, strict=True) if not ph] if phys else active
        if phys:
            self._step_physics(phys)
        t0 = _time.perf_counter()
        for p, f in zip(kin, self._frames(kin), strict=True):
            step_kinematic(p, f, self.tick)
        self.timing["kinematic"] += _time.perf_counter() - t0

    def _step_physics(self, peds: list[Pedestrian]) -> None:
        t0 = _time.perf_counter()
        cfg = self.env_cfg
        frames = self._frames(peds, self.tick - 1)  # the frame each pedestrian is at
        goals = self._frames(peds, self.tick - 1 + cfg.goal_lookahead)  # the motion goal observed
        obs = observe(peds, frames, goals, cfg, self.terrain, self.policy.with_prior)
        t1 = _time.perf_counter()
        actions = np.clip(self.policy(obs), -1.0, 1.0)
        t2 = _time.perf_counter()
        f1 = [f + 1 for f in frames]
        fc = f1 if cfg.feedforward else frames
        hinge = np.stack([p.pool.hinge[f] for p, f in zip(peds, fc, strict=True)])
        hinge_vel = np.stack([p.pool.hinge_vel[f] for p, f in zip(peds, fc, strict=True)])
        models = [self.worlds.model(p.body) for p in peds]
        lo, hi = np.stack([m[1] for m in models]), np.stack([m[2] for m in models])
        ratio = np.stack([m[3] for m in models])
        ctrl = control.pd_targets(actions, hinge, hinge_vel, ratio, cfg.action_scale, cfg.residual_actions,
                                  cfg.feedforward, lo, hi)  # fmt: skip
        assist = self.policy.assist
        if self.vehicle_slots:  # a car about to touch a body releases its assist before this frame's physics
            self.vehicles.place(peds)
            self.vehicles.release_on_contact(peds)
        helped = np.array([p.fallen_at is None and p.released_at is None for p in peds])
        helped &= assist > 0.0
        force, torque = assist_wrenches(peds, f1, assist, cfg, helped)
        weights = np.array([self.worlds.weight(p.body) for p in peds])
        self.assist_tally.add(*set_inputs(peds, ctrl, force, torque, weights))
        t3 = _time.perf_counter()
        self.worlds.step(peds)
        if self.vehicle_slots:
            self.vehicles.count_contacts(peds, self.time)
        t4 = _time.perf_counter()
        now = self.time
        pos = read_poses(peds)
        down = fallen(pos[..., 2] - self.terrain.height_at(pos[..., :2]), self.termination)
        self.falls += flag_falls(peds, down, now)
        for p in peds:
            if p.fallen_at is not None and p.fallen_at < now and now - p.fallen_at >= self.recover_after:
                f = self._frame(p)
                self.worlds.init(p, f)
                start_from_reference_velocities(p, f)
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
        self.vehicles.set(boxes)

    # -- reading out --------------------------------------------------------------------------------
    def assist_figures(self) -> dict:
        """The assist over every physics pedestrian-frame so far, its releases and its scale.

        Keys: ``env.control.AssistTally.figures``'s (None without physics frames), ``assist_releases``,
        ``assist`` and ``assist_boost`` (the policy's scale and its scale near a fall; None without a policy).
        """
        return assist_summary(self.assist_tally, self.assist_releases, self.policy)

    def states(self) -> StateBatch:
        """Every active pedestrian's state now: a sequence of ``PedestrianState`` kept as arrays (``StateBatch``)."""
        peds = [p for p in self.pedestrians.values() if p.active]
        if not peds:
            return StateBatch.empty()
        physics = self._physics_flags(peds)
        weights = [self.worlds.weight(p.body) if ph else 1.0 for p, ph in zip(peds, physics, strict=True)]  # N
        return read_states(peds, self._frames(peds), physics, weights, self.policy is None)

    def close(self) -> None:
        """Stop the worker threads and the planner's process (a background plan still running is dropped)."""
        self.worlds.close()
        self.planner.close()
        self._pending.clear()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
