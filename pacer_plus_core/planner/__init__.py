"""Kinematic locomotion planner: trajectory → full-body reference, with masked content composited in.

``plan`` is the entry point (``plan_many``: a crowd's paths at once): motion matching over the
shipped locomotion (``planner.py``), foot locking and terrain placement (``footlock.py``), content
compositing (``composite.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.metrics import foot as foot_metrics
from pacer_plus_core.metrics import tracking
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.align import align_to_trajectory
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.skeleton import forward_kinematics, sole_positions
from pacer_plus_core.planner.composite import composite
from pacer_plus_core.planner.database import MotionDatabase, default_database
from pacer_plus_core.planner.planner import HeightFn, PlannerConfig, Playback, plan_locomotion, plan_locomotion_many
from pacer_plus_core.trajectory import Trajectory

__all__ = ["PlanResult", "PlannerConfig", "evaluate_plan", "plan", "plan_many"]


@dataclass(frozen=True)
class PlanResult:
    """A planned reference.

    Attributes:
        reference: the full-body reference clip (30 fps); its ``mask`` is the user-content mask
            (None when there is no content).
        content_mask: ``(T, 24)`` bool, True where a joint shows user content.
        content_weight: ``(T,)`` blend weight of the content.
        trajectory: the path planned for.
        start_time: trajectory time of frame 0.
        playback: the matching decisions (database frame per output frame).
        height_fn: the terrain used (None: flat).
    """

    reference: MotionClip
    content_mask: np.ndarray
    content_weight: np.ndarray
    trajectory: Trajectory
    start_time: float
    playback: Playback
    height_fn: HeightFn | None = None

    @property
    def times(self) -> np.ndarray:
        """Trajectory time of every frame."""
        return self.start_time + np.arange(self.reference.num_frames) / cv.CONTROL_HZ


def plan(
    trajectory: Trajectory,
    content: MotionClip | None = None,
    part: cv.BodyPart | str | list[str] | tuple[str, ...] | None = None,
    content_start: float | None = None,
    blend: float = 0.3,
    height_fn: HeightFn | None = None,
    duration: float | None = None,
    config: PlannerConfig = PlannerConfig(),
    database: MotionDatabase | None = None,
) -> PlanResult:
    """Plan a reference motion along ``trajectory``, optionally with masked content.

    Args:
        trajectory: the path (``Trajectory``).
        content: a content clip (gesture, library clip, imported file, text match), or None.
        part: body part the content drives: a preset, or a list of body / joint names (default: the
            clip's own part, else whole body).
        content_start: trajectory time the content starts (default: 1 s after the path starts).
        blend: blend-in and blend-out window of the content (s).
        height_fn: terrain height function (None: flat ground).
        duration: seconds to plan (default: the trajectory plus 1 s).
        config: planner settings.
        database: motion database (default: shipped locomotion).
    """
    db = database or default_database(config.styles)
    start = float(trajectory.times[0])
    local, root, play = plan_locomotion(trajectory, duration, start, config, db, height_fn)
    t = local.shape[0]
    content_mask = np.zeros((t, cv.NUM_BODIES), dtype=bool)
    weight = np.zeros(t)
    if content is not None:
        chosen = part if part is not None else content.meta.get("part", cv.BodyPart.WHOLE.value)
        if isinstance(chosen, list | tuple):  # body or joint names (a JointTrajectory's joint_names)
            part_mask = np.zeros(cv.NUM_BODIES, dtype=bool)
            part_mask[list(cv.bodies_from_names(chosen))] = True
        else:
            part_mask = np.array(cv.body_part_mask(chosen))
        whole = bool(part_mask[0])
        c_start = start + 1.0 if content_start is None else float(content_start)
        b = min(blend, 0.5 * content.duration)
        aligned = align_to_trajectory(content, trajectory, c_start, b, b, follow=not whole)
        if whole and height_fn is not None:
            lifted = aligned.clip.root_pos.copy()
            lifted[:, 2] += np.asarray(height_fn(lifted[:, :2]))
            aligned = type(aligned)(aligned.clip.replace(root_pos=lifted), aligned.start_time, aligned.weight)
        local, root, content_mask, weight = composite(local, root, start, aligned, part_mask)
    return _result(trajectory, start, local, root, play, height_fn, content, content_mask, weight)


def plan_many(trajectories: list[Trajectory], height_fn: HeightFn | None = None,
              config: PlannerConfig = PlannerConfig(),
              database: MotionDatabase | None = None) -> list[PlanResult]:  # fmt: skip
    """``plan`` of each trajectory without content, all matched at once (a crowd: ``plan_locomotion_many``).

    The same plans as ``plan(trajectory, height_fn=height_fn, config=config)`` one by one.
    """
    db = database or default_database(config.styles)
    out = []
    for traj, (local, root, play) in zip(trajectories, plan_locomotion_many(trajectories, config, db, height_fn),
                                         strict=True):  # fmt: skip
        out.append(_result(traj, float(traj.times[0]), local, root, play, height_fn))
    return out


def _result(trajectory: Trajectory, start: float, local: np.ndarray, root: np.ndarray, play: Playback,
            height_fn: HeightFn | None, content: MotionClip | None = None, content_mask: np.ndarray | None = None,
            weight: np.ndarray | None = None) -> PlanResult:  # fmt: skip
    t = local.shape[0]
    if content_mask is None:
        content_mask, weight = np.zeros((t, cv.NUM_BODIES), dtype=bool), np.zeros(t)
    reference = MotionClip(
        name="plan", fps=float(cv.CONTROL_HZ), root_pos=root, local_rot=local,
        mask=content_mask if content is not None else None, category="plan",
        source="pacer_plus planner", meta={"content": content.name if content is not None else None},
    )  # fmt: skip
    return PlanResult(reference, content_mask, weight, trajectory, start, play, height_fn)


def evaluate_plan(result: PlanResult, database: MotionDatabase | None = None) -> dict[str, float]:
    """Quality figures of a plan (the ``pacer-plus plan --json`` payload, without timing)."""
    db = database or default_database()
    ref = result.reference
    pos, grot = forward_kinematics(ref.local_rot, ref.root_pos)
    soles = sole_positions(pos, grot)
    if result.height_fn is not None:
        soles = soles.copy()
        soles[..., 2] -= np.asarray(result.height_fn(soles[..., :2]))
    err = np.linalg.norm(ref.root_pos[:, :2] - result.trajectory.position(result.times), axis=1)
    ang = mc.angular_velocity(ref.local_rot[:, 1:], ref.fps)
    acc = np.linalg.norm(np.diff(ang, axis=0), axis=-1) * ref.fps if ref.num_frames > 2 else np.zeros(1)
    return {
        "root_error_mean_m": float(err.mean()),
        "root_error_max_m": float(err.max()),
        "foot_skating": foot_metrics.foot_skate_mm(soles),
        "source_foot_skating": float(np.mean(db.segment_skating[db.segment[result.playback.index]])),
        "penetration_mm": foot_metrics.penetration_mm(soles),
        "jitter": tracking.jitter(pos, ref.fps),
        "max_joint_ang_acc_rad_s2": float(acc.max()),
        "frames": ref.num_frames,
    }
