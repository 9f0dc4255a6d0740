"""Planning a runtime pedestrian's reference: the plan, its warnings, and the checks around it."""

from __future__ import annotations

import mmap
import multiprocessing
import os
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from pacer_plus_core.env.references import FRAME_LAYOUT, ReferencePool, blend_pool, plan_pose, pool_from_plans
from pacer_plus_core.motion.clip import HingeTrack, MotionClip
from pacer_plus_core.motion.io import resolve_content
from pacer_plus_core.planner import PlanResult, plan, plan_many
from pacer_plus_core.planner.planner import plan_frames
from pacer_plus_core.terrain import Terrain
from pacer_plus_core.trajectory import Trajectory

PARALLEL_PLANS_MIN = 16
"""``Simulation.add_many`` plans in worker processes from this many content-free pedestrians on."""


def off_terrain_warning(terrain: Terrain, traj: Trajectory) -> str | None:
    """A warning when ``traj`` leaves ``terrain`` (beyond its border there is no ground), else None."""
    at = traj.position(np.linspace(traj.times[0], traj.times[-1], max(2, int(traj.duration * 10) + 1)))
    off = ~terrain.contains(at)
    if not off.any():
        return None
    x, y = at[int(np.argmax(off))]  # beyond the border there is no ground: a physics body falls there, over and over
    return (f"path leaves the {' x '.join(f'{v:g}' for v in terrain.size)} m terrain at ({x:.1f}, {y:.1f}) m; "
            "beyond its border there is no ground")  # fmt: skip


def plan_plain(traj: Trajectory, parts, terrain: Terrain) -> tuple[PlanResult, list[str]]:
    """The plan of a pedestrian without content (a worker process's job in ``add_many``)."""
    warning = off_terrain_warning(terrain, traj)
    result = plan(traj, content=None, part=parts, content_start=None, height_fn=terrain, duration=None)
    return result, [warning] if warning else []


PLAN_BATCH = 256
"""Paths a worker of ``plan_in_processes`` matches at once (``planner.plan_many``): the matching
loop's per-frame cost is shared by the batch (a 20 s plan's matching ~21 ms in batches of 48,
~15 ms in batches of 250)."""


class PoolArena:
    """Shared memory that a batch's reference pools are written into by a forked worker.

    One anonymous shared mapping (``mmap``, inherited by workers forked after it is made) holds the
    ``FRAME_LAYOUT`` arrays of every pool of the batch, one after the other; a worker makes each
    plan's pool in its rows (``rows``) and the parent takes views of them (``pool``), so the
    ~2.6 MB of a 20 s plan's pool is never pickled, piped and unpickled (which cost the parent a
    third of a worker's time for the plan). The mapping lives as long as a view of it does.
    """

    def __init__(self, frames: list[int]) -> None:
        self.starts = np.concatenate([[0], np.cumsum(frames)]).astype(np.int64)
        total = int(self.starts[-1])
        sizes = {name: total * int(np.prod(shape)) * np.dtype(dtype).itemsize
                 for name, (shape, dtype) in FRAME_LAYOUT.items()}  # fmt: skip
        self._buf = mmap.mmap(-1, max(sum(sizes.values()), 1))  # MAP_SHARED | MAP_ANONYMOUS
        self.arrays: dict[str, np.ndarray] = {}
        at = 0
        for name, (shape, dtype) in FRAME_LAYOUT.items():
            count = total * int(np.prod(shape))
            self.arrays[name] = np.frombuffer(self._buf, dtype, count, at).reshape(total, *shape)
            at += sizes[name]

    def rows(self, k: int) -> dict[str, np.ndarray]:
        """Plan ``k``'s rows of every array (views), for ``pool_from_plans(..., out=)``."""
        a, b = self.starts[k], self.starts[k + 1]
        return {name: arr[a:b] for name, arr in self.arrays.items()}

    def pool(self, k: int) -> ReferencePool:
        """Plan ``k``'s pool: views of its rows."""
        return ReferencePool.of_frame_arrays(self.rows(k), np.array([0, self.starts[k + 1] - self.starts[k]]))


_arenas: list[PoolArena] = []  # plan_in_processes's batches' arenas, inherited by its forked workers
_arenas_lock = threading.Lock()  # one plan_in_processes at a time owns them (two threads' calls take turns)


def plan_in_processes(trajectories: list[Trajectory], terrain: Terrain,
                      processes: int) -> list[tuple[PlanResult, list[str], ReferencePool]]:  # fmt: skip
    """``plan_plain`` of each trajectory, with its reference pool, in ``processes`` forked workers.

    Planning is Python: threads would share a core. Each worker plans batches of up to
    ``PLAN_BATCH`` paths with ``planner.plan_many`` (the same plans as one by one) and writes their
    pools into the batch's ``PoolArena``.

    Fork: the workers inherit the loaded modules (a fresh interpreter would import torch again)
    and the arenas.
    """
    n = len(trajectories)
    count = processes * max(1, -(-n // (processes * PLAN_BATCH)))  # a multiple of the workers: even shares
    size = max(1, -(-n // count))
    batches = [trajectories[k : k + size] for k in range(0, n, size)]
    with _arenas_lock:
        _arenas[:] = [PoolArena([plan_frames(t) for t in batch]) for batch in batches]
        try:
            with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context("fork")) as pool:
                done = list(pool.map(_plan_batch_pooled, batches, [terrain] * len(batches), range(len(batches))))
            rows = []
            for arena, batch in zip(_arenas, done, strict=True):
                rows += [(result, warnings, pool if pool is not None else arena.pool(k))
                         for k, (result, warnings, pool) in enumerate(batch)]  # fmt: skip
            return rows
        finally:
            _arenas.clear()  # (each pool keeps its arena alive)


def _plan_batch_pooled(trajs: list[Trajectory], terrain: Terrain,
                       batch: int) -> list[tuple[PlanResult, list[str], ReferencePool | None]]:  # fmt: skip
    """``plan_plain`` of each of ``trajs`` (matched at once), each plan's pool in ``_arenas[batch]``.

    A worker's job: the pool costs ~10 ms a plan too. A pool comes back as None when it is in the
    arena (a plan of another length than reserved comes back whole).
    """
    out = []
    arena = _arenas[batch]
    for k, (traj, result) in enumerate(zip(trajs, plan_many(trajs, height_fn=terrain), strict=True)):
        warning = off_terrain_warning(terrain, traj)
        reserved = arena.starts[k + 1] - arena.starts[k] == result.reference.num_frames
        pool = pool_from_plans([result], out=arena.rows(k) if reserved else None)
        out.append((result, [warning] if warning else [], None if reserved else pool))
    return out


def warm_kernels() -> None:
    """Compile the planner's and the pools' numba kernels, or load them from their on-disk cache.

    The first run in a checkout compiles them (~10 s, cached in ``__pycache__``); later processes
    load them in ~0.3 s on their first plan. ``BackgroundPlanner.warm`` runs this in its worker, and
    ``make`` once after installing, so that no first plan waits for a compiler.
    """
    paths = [Trajectory.from_waypoints(np.array([[0.0, 0.0], [1.5, 0.0], [1.5, 1.0]]), speed=1.2),
             Trajectory.from_waypoints(np.array([[0.0, 1.0], [1.0, 1.0]]), speed=0.8)]  # fmt: skip
    results = [*plan_many(paths), plan(paths[0])]
    for result in results:
        blend_pool(pool_from_plans([result]), result, plan_pose(result, 5), 3)


def same_path(a: Trajectory, b: Trajectory) -> bool:
    """Whether two trajectories have the same times and points (exactly)."""
    return a.times.shape == b.times.shape and np.array_equal(a.times, b.times) and np.array_equal(a.points, b.points)


def resolve(content: str | MotionClip | HingeTrack) -> tuple[MotionClip, str | None]:
    """A content name, file, clip or ``HingeTrack`` → the clip and the body part it names (None: the caller's)."""
    if isinstance(content, MotionClip):
        return content, None
    if isinstance(content, HingeTrack):  # hinge angles (a ROS JointTrajectory): made into a clip here
        return content.clip(), None

    clip, part = resolve_content(content)
    return clip, (part.value if part is not None else None)


def plan_with_content(traj: Trajectory, content: str | MotionClip | None, parts, terrain: Terrain,
                      content_start: float | None = None) -> tuple[PlanResult, list[str]]:  # fmt: skip
    """The plan of ``traj`` with ``content`` on ``parts``, and the warnings met; pure (thread-safe).

    Content that cannot be resolved or composited is dropped with a warning; the path is planned
    without it. The content starts ``content_start`` seconds of trajectory time (default 0.5 s
    after its first point).
    """
    if content is None:
        return plan_plain(traj, parts, terrain)
    warning = off_terrain_warning(terrain, traj)
    warnings = [warning] if warning else []
    clip, part = None, None
    try:
        clip, part = resolve(content)
    except (ValueError, OSError) as exc:
        warnings.append(f"content {content!r} dropped ({exc})")
    part = parts or part
    begin = float(traj.times[0]) + 0.5 if content_start is None else content_start
    duration = None  # the planner's default: the trajectory plus 1 s
    if clip is not None:  # long enough for the content (a standing pedestrian's path lasts 0 s)
        duration = max(float(traj.duration) + 1.0, begin - float(traj.times[0]) + clip.duration + 1.0)
    try:
        result = plan(traj, content=clip, part=part, content_start=begin if clip is not None else None,
                      height_fn=terrain, duration=duration)  # fmt: skip
    except ValueError as exc:
        if clip is None:
            raise
        warnings.append(f"content {content!r} dropped ({exc})")
        result = plan(traj, height_fn=terrain)
    return result, warnings


_worker_terrain: Terrain | None = None  # a background planner process's terrain (set once when it starts)


MAX_PLAN_LAG_S = 0.5
"""A background plan that takes over later than this after its request counts its path's time from
this long before it takes over, not from the request: its pedestrian kept walking its old path (or
stood at its end) meanwhile, and a plan seconds late would otherwise put the reference seconds
along the new path — a yank that fells a physics body (``Simulation.request_path``)."""

WORKER_NICE = 10
"""How much lower the background planner's priority is than the loop's (``os.nice``): re-plans yield to stepping."""


def _start_worker(terrain: Terrain) -> None:
    global _worker_terrain
    _worker_terrain = terrain
    os.nice(WORKER_NICE)


def _plan_in_worker(traj: Trajectory, content, parts,
                    content_start) -> tuple[PlanResult, list[str], float, ReferencePool]:  # fmt: skip
    t0 = time.perf_counter()
    result, warnings = plan_with_content(traj, content, parts, _worker_terrain, content_start)
    return result, warnings, time.perf_counter() - t0, pool_from_plans([result])  # the pool is made here too


class BackgroundPlanner:
    """Re-plans in one worker process, so that planning (Python) never holds the stepping loop's GIL.

    A planning thread shares the interpreter lock with the loop that steps and publishes: every
    C call of the loop (MuJoCo, numpy, rclpy) then waits for the planner to let go of it, and a
    30 Hz loop loses frames. The worker runs at a lower priority (``WORKER_NICE``) so that on a busy
    machine the loop gets the cores first, and gets the terrain once when it starts; each job sends a
    trajectory and the content and returns ``(plan, warnings, seconds)``. The worker is forked: a
    spawned or forkserver worker imports the caller's main module again, which breaks any script
    without a ``__main__`` guard; the forked child runs only the planner (Python and numpy), never
    the caller's other threads' code (a ROS node's DDS, the physics pool). A worker that dies is
    replaced on the next ``submit``.
    """

    def __init__(self, terrain: Terrain) -> None:
        self.terrain = terrain
        self._pool: ProcessPoolExecutor | None = None
        self._lags: list[float] = []  # seconds from each request to its plan taking over (simulated time)

    def took_over(self, lag_s: float) -> None:
        """Note that a plan took over ``lag_s`` simulated seconds after its request."""
        self._lags.append(lag_s)
        del self._lags[:-10_000]

    def lag_figures(self) -> dict:
        """The last 10,000 background plans' request-to-takeover lags: count, mean, p95, max (s), how many late."""
        lags = np.asarray(self._lags or [0.0])
        return {"replans": len(self._lags), "replan_lag_mean_s": round(float(lags.mean()), 3),
                "replan_lag_p95_s": round(float(np.percentile(lags, 95)), 3),
                "replan_lag_max_s": round(float(lags.max()), 3),
                "replans_late": int((lags > MAX_PLAN_LAG_S).sum())}  # fmt: skip

    def _start(self) -> ProcessPoolExecutor:
        ctx = multiprocessing.get_context("fork")
        return ProcessPoolExecutor(1, mp_context=ctx, initializer=_start_worker, initargs=(self.terrain,))

    def submit(self, traj: Trajectory, content, parts, content_start: float | None = None) -> Future:
        """Plan ``traj`` as ``plan_with_content`` does, in the worker.

        The future gives ``(plan, warnings, seconds, pool)``: ``pool`` is the plan's reference pool
        (``env.references.pool_from_plans``), made in the worker as well; a re-path blends it in
        (``blend_pool``).
        """
        if self._pool is None:
            self._pool = self._start()
        try:
            return self._pool.submit(_plan_in_worker, traj, content, parts, content_start)
        except (BrokenProcessPool, RuntimeError):  # the worker died (killed, out of memory): a new one
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._start()
            return self._pool.submit(_plan_in_worker, traj, content, parts, content_start)

    def warm(self) -> None:
        """Start the worker now, with the motion database built and its kernels loaded (``warm_kernels``).

        A first plan otherwise waits ~2 s for the worker and the database.

        The database is built here, before the fork, so that the worker inherits it and a caller
        that plans in its own process (``Simulation.add``) finds it too.
        """
        if self._pool is None:
            from pacer_plus_core.planner.database import default_database

            default_database()
            self._pool = self._start()
            self._pool.submit(warm_kernels)

    def close(self) -> None:
        """Stop the worker (a plan still running is waited for and dropped)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
