"""Planning a runtime pedestrian's reference: the plan, its warnings, and the checks around it."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.io import resolve_content
from pacer_plus_core.planner import PlanResult, plan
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


def plan_in_processes(trajectories: list[Trajectory], parts: list, terrain: Terrain,
                      processes: int) -> list[tuple[PlanResult, list[str]]]:  # fmt: skip
    """``plan_plain`` of each trajectory in ``processes`` forked workers (planning is Python: threads share a core).

    Fork: the workers inherit the loaded modules (a fresh interpreter would import torch again).
    """
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(plan_plain, trajectories, parts, [terrain] * len(trajectories),
                             chunksize=max(1, len(trajectories) // (4 * processes))))  # fmt: skip


def same_path(a: Trajectory, b: Trajectory) -> bool:
    """Whether two trajectories have the same times and points (exactly)."""
    return a.times.shape == b.times.shape and np.array_equal(a.times, b.times) and np.array_equal(a.points, b.points)


def resolve(content: str | MotionClip) -> tuple[MotionClip, str | None]:
    """A content name, file or clip → the clip and the body part it names (None: the caller's)."""
    if isinstance(content, MotionClip):
        return content, None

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
