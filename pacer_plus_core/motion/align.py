"""Place a content clip on a trajectory at a start time, with blend-in / blend-out windows.

This is the paper's manual-scenario mode: the clip's root is aligned in position and heading with
the trajectory at the start time. ``follow=True`` keeps aligning it every frame (an in-place
gesture performed while walking); otherwise the clip's own root motion continues from there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.clip import MotionClip, MotionError
from pacer_plus_core.trajectory import Trajectory


@dataclass(frozen=True)
class AlignedContent:
    """A clip in the world, on a trajectory's timeline.

    Attributes:
        clip: the placed clip (world root path and heading).
        start_time: trajectory time of the clip's first frame (s).
        weight: ``(T,)`` blend envelope in [0, 1]: eases in over the blend-in window, out over the
            blend-out window (smoothstep), 1 in between.
    """

    clip: MotionClip
    start_time: float
    weight: np.ndarray

    @property
    def end_time(self) -> float:
        """Trajectory time of the last frame (s)."""
        return self.start_time + self.clip.duration

    def frame_at(self, t: float) -> int | None:
        """Clip frame shown at trajectory time ``t`` (None outside the clip)."""
        k = round((t - self.start_time) * self.clip.fps)
        return k if 0 <= k < self.clip.num_frames else None


def blend_envelope(n: int, fps: float, blend_in: float, blend_out: float) -> np.ndarray:
    """``(n,)`` weights: smoothstep ramps of ``blend_in`` and ``blend_out`` seconds at the ends."""
    t = np.arange(n) / fps
    total = (n - 1) / fps
    w = np.ones(n)
    if blend_in > 0:
        u = np.clip(t / blend_in, 0, 1)
        w = np.minimum(w, u * u * (3 - 2 * u))
    if blend_out > 0:
        u = np.clip((total - t) / blend_out, 0, 1)
        w = np.minimum(w, u * u * (3 - 2 * u))
    return w


def align_to_trajectory(
    clip: MotionClip,
    trajectory: Trajectory,
    start_time: float,
    blend_in: float = 0.3,
    blend_out: float = 0.3,
    follow: bool = False,
) -> AlignedContent:
    """Align ``clip`` with ``trajectory`` at ``start_time``.

    Args:
        clip: content (any clip; gestures stand in place).
        trajectory: the pedestrian's path.
        start_time: when the content starts (s, trajectory time).
        blend_in, blend_out: envelope ramps (s); together at most the clip's duration.
        follow: re-align position and heading every frame (content performed while walking).

    Raises:
        MotionError: for negative or too long blend windows or a non-finite start time.
    """
    if not np.isfinite(start_time):
        raise MotionError(f"clip {clip.name!r}: start time must be finite")
    if blend_in < 0 or blend_out < 0 or blend_in + blend_out > clip.duration + 1e-9:
        raise MotionError(
            f"clip {clip.name!r}: blend windows {blend_in}+{blend_out} s must be >= 0 and fit its {clip.duration:.2f} s"
        )
    yaw0 = rot.heading_angle(clip.local_rot[0, 0])
    rel = rot.quat_apply(rot.quat_from_heading(-yaw0), clip.root_pos - clip.root_pos[0] * np.array([1, 1, 0]))
    if follow:
        times = start_time + np.arange(clip.num_frames) / clip.fps
        xy, yaw = trajectory.position(times), trajectory.heading(times)
        # keep the clip's root motion relative to its own start only in height
        rel_frame = rel * np.array([0.0, 0.0, 1.0])
    else:
        xy = np.broadcast_to(trajectory.position(start_time), (clip.num_frames, 2))
        yaw = np.full(clip.num_frames, float(trajectory.heading(start_time)))
        rel_frame = rel
    turn = rot.quat_from_heading(yaw)
    root = rot.quat_apply(turn, rel_frame) + np.concatenate([xy, np.zeros((clip.num_frames, 1))], axis=1)
    local = clip.local_rot.copy()
    local[:, 0] = rot.quat_mul(turn, rot.quat_mul(rot.quat_from_heading(np.asarray(-yaw0)), clip.local_rot[:, 0]))
    weight = blend_envelope(clip.num_frames, clip.fps, blend_in, blend_out)
    return AlignedContent(clip.replace(root_pos=root, local_rot=local), float(start_time), weight)
