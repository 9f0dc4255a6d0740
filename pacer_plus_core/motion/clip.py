"""The motion clip type and the operations on it (all pure: they return new clips).

A clip is rotations plus a root path, in the project's conventions: ``local_rot[:, 0]`` is the
pelvis's world rotation, ``local_rot[:, j]`` the rotation of body j relative to its parent (all
zero = SMPL T-pose), ``root_pos`` the pelvis joint in the world (z-up, m). Positions of the other
bodies come from forward kinematics on a ``Skeleton``, so one clip plays on every body size.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numba
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core import rotations_jit as rj
from pacer_plus_core.metrics import foot as foot_metrics
from pacer_plus_core.motion.skeleton import Skeleton, default_skeleton, forward_kinematics, sole_positions


class MotionError(ValueError):
    """Invalid motion data; the message names the clip or file and the problem."""


@dataclass(frozen=True)
class MotionClip:
    """A motion clip.

    Attributes:
        name: identifier (library key or file stem).
        fps: frames per second.
        root_pos: ``(T, 3)`` pelvis joint position (m).
        local_rot: ``(T, 24, 4)`` w-first unit quaternions (row 0: root world rotation).
        mask: ``(T, 24)`` bool, True where a joint carries content to track; None = all joints.
        labels: text descriptions ("wave with the right hand", ...), first is the main one.
        category: "locomotion", "gesture", "skill", or "user".
        source: where the data came from (file, dataset, author).
        licence: licence of the source data.
        loop: the clip is cyclic (its last frame continues into its first).
    """

    name: str
    fps: float
    root_pos: np.ndarray
    local_rot: np.ndarray
    mask: np.ndarray | None = None
    labels: tuple[str, ...] = ()
    category: str = "user"
    source: str = ""
    licence: str = ""
    loop: bool = False
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Validate shapes and values; normalise quaternions (on a copy)."""
        where = f"clip {self.name!r}"
        root = np.asarray(self.root_pos, dtype=np.float64)
        rots = np.asarray(self.local_rot, dtype=np.float64)
        if rots.ndim != 3 or rots.shape[1:] != (cv.NUM_BODIES, 4):
            raise MotionError(f"{where}: local_rot must be (T, 24, 4), got {rots.shape}")
        if root.shape != (rots.shape[0], 3):
            raise MotionError(f"{where}: root_pos must be (T, 3) with T={rots.shape[0]}, got {root.shape}")
        if rots.shape[0] == 0:
            raise MotionError(f"{where}: zero-length clip")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise MotionError(f"{where}: fps must be positive, got {self.fps}")
        if not (np.all(np.isfinite(root)) and np.all(np.isfinite(rots))):
            bad = np.flatnonzero(~(np.isfinite(root).all(1) & np.isfinite(rots).all((1, 2))))
            raise MotionError(f"{where}: non-finite values (NaN/inf) in frames {bad[:5].tolist()}")
        norms = np.linalg.norm(rots, axis=-1)
        if np.any(norms < 1e-6):
            raise MotionError(f"{where}: zero quaternion in frame {int(np.argwhere(norms < 1e-6)[0, 0])}")
        object.__setattr__(self, "root_pos", root)
        object.__setattr__(self, "local_rot", rots / norms[..., None])
        if self.mask is not None:
            mask = np.asarray(self.mask, dtype=bool)
            if mask.shape != (rots.shape[0], cv.NUM_BODIES):
                raise MotionError(f"{where}: mask must be (T, 24), got {mask.shape}")
            object.__setattr__(self, "mask", mask)
        object.__setattr__(self, "labels", tuple(self.labels))

    @property
    def num_frames(self) -> int:
        """Number of frames T."""
        return self.local_rot.shape[0]

    @property
    def duration(self) -> float:
        """Length in seconds, ``(T - 1) / fps`` (a single frame lasts 0 s)."""
        return (self.num_frames - 1) / self.fps

    def replace(self, **changes) -> MotionClip:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    def full_mask(self) -> np.ndarray:
        """``(T, 24)`` mask, all True when the clip has none."""
        if self.mask is None:
            return np.ones((self.num_frames, cv.NUM_BODIES), dtype=bool)
        return self.mask


@dataclass(frozen=True, eq=False)
class HingeTrack:
    """Content given as hinge angles at times (a ROS ``JointTrajectory``), validated, not yet a clip.

    ``clip()`` makes the ``MotionClip`` (rotations from the angles, resampled to 30 fps): the
    part that costs (~1 ms), done where the content is planned, off a node's loop.

    Attributes:
        columns: ``cv.JOINT_NAMES`` index of each angle column.
        angles: ``(K, len(columns))`` radians.
        times: ``(K,)`` seconds, strictly increasing.
        bodies: the bodies the angles move (the content's mask).
        source: where it came from.
    """

    columns: tuple[int, ...]
    angles: np.ndarray
    times: np.ndarray
    bodies: tuple[str, ...]
    source: str = "trajectory_msgs/JointTrajectory"

    def clip(self) -> MotionClip:
        """The clip: the named hinges as given, every other joint at rest and masked out."""
        hinges = np.zeros((len(self.times), cv.NUM_DOF))
        hinges[:, list(self.columns)] = self.angles
        times = np.asarray(self.times, dtype=np.float64)
        local = np.concatenate([rot.quat_identity((len(times), 1)), local_rot_from_hinges(hinges)], axis=1)
        root = np.tile([0.0, 0.0, 0.93], (len(times), 1))
        if len(times) == 1:  # a held pose: one second of it
            times = np.array([0.0, 1.0])
            local, root = np.repeat(local, 2, axis=0), np.repeat(root, 2, axis=0)
        fps = cv.CONTROL_HZ
        query = np.arange(0.0, times[-1] - times[0] + 1e-9, 1.0 / fps) + times[0]
        root_q, local_q, _ = interpolate(times, root, local, query)
        mask = np.zeros((len(query), cv.NUM_BODIES), dtype=bool)
        mask[:, [cv.BODY_INDEX[b] for b in self.bodies]] = True
        return MotionClip(name="joint_trajectory", fps=float(fps), root_pos=root_q, local_rot=local_q, mask=mask,
                          source=self.source)  # fmt: skip


def fk(clip: MotionClip, skeleton: Skeleton | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World body positions ``(T, 24, 3)`` and rotations ``(T, 24, 4)`` of a clip."""
    return forward_kinematics(clip.local_rot, clip.root_pos, skeleton)


def soles(clip: MotionClip, skeleton: Skeleton | None = None) -> np.ndarray:
    """World positions ``(T, K, 3)`` of the skeleton's sole points."""
    pos, grot = fk(clip, skeleton)
    return sole_positions(pos, grot, skeleton)


def linear_velocity(positions: np.ndarray, fps: float) -> np.ndarray:
    """Velocities (m/s) of ``(T, ..., 3)`` positions by central differences (one-sided at ends)."""
    if positions.shape[0] < 2:
        return np.zeros_like(positions)
    return np.gradient(positions, 1.0 / fps, axis=0)


def angular_velocity(rotations: np.ndarray, fps: float) -> np.ndarray:
    """World angular velocities (rad/s) of ``(T, ..., 4)`` rotations by forward differences.

    The last frame repeats the previous value.
    """
    if rotations.shape[0] < 2:
        return np.zeros((*rotations.shape[:-1], 3))
    q = np.ascontiguousarray(rotations, dtype=np.float64)
    out = np.empty((*q.shape[:-1], 3))
    _angular_velocity_kernel(q.reshape(len(q), -1, 4), float(fps), out.reshape(len(q), -1, 3))
    return out


@numba.njit(cache=True, nogil=True)
def _angular_velocity_kernel(q, fps, out):  # pragma: no cover - compiled
    """``rotations.angular_velocity`` of consecutive frames of ``(T, J, 4)`` into ``out`` (the last repeated)."""
    dt = 1.0 / fps
    for t in range(len(q) - 1):
        for j in range(q.shape[1]):
            w = rj.quat_to_axis_angle(rj.quat_mul(rj.quat(q[t + 1], j), rj.quat_conjugate(rj.quat(q[t], j))))
            out[t, j] = (w[0] / dt, w[1] / dt, w[2] / dt)
    out[-1] = out[-2]


def hinge_velocity(hinges: np.ndarray, fps: float) -> np.ndarray:
    """Rates (rad/s) of ``(T, D)`` hinge angles: ``np.gradient`` of ``np.unwrap`` along time, compiled.

    The same numbers as the numpy expression (each column unwrapped and differenced in the same
    order; tested).
    """
    h = np.ascontiguousarray(hinges, dtype=np.float64)
    out = np.empty_like(h)
    if len(h) < 2:
        out[:] = 0.0
        return out
    _hinge_velocity_kernel(h, float(fps), out)
    return out


@numba.njit(cache=True, nogil=True)
def _hinge_velocity_kernel(h, fps, out):  # pragma: no cover - compiled
    dx = 1.0 / fps
    t, n = h.shape
    up = np.empty_like(h)
    up[0] = h[0]
    correct = np.zeros(n)
    for k in range(1, t):  # np.unwrap: period 2 pi, discontinuity pi
        for d in range(n):
            dd = h[k, d] - h[k - 1, d]
            if abs(dd) >= np.pi:  # (a smaller step is not corrected)
                ddmod = (dd + np.pi) % (2.0 * np.pi) - np.pi
                if ddmod == -np.pi and dd > 0:
                    ddmod = np.pi
                correct[d] += ddmod - dd
            up[k, d] = h[k, d] + correct[d]
    for d in range(n):  # np.gradient: one-sided at the ends, central inside
        out[0, d] = (up[1, d] - up[0, d]) / dx
        out[t - 1, d] = (up[t - 1, d] - up[t - 2, d]) / dx
    for k in range(1, t - 1):
        for d in range(n):
            out[k, d] = (up[k + 1, d] - up[k - 1, d]) / (2.0 * dx)


def foot_contacts(
    clip: MotionClip, skeleton: Skeleton | None = None, height: float = 0.03, speed: float = 0.3
) -> np.ndarray:
    """``(T, 2)`` bool contact labels (left, right).

    A foot is in contact when one of its sole points is below ``height`` (m) and moving slower
    than ``speed`` (m/s) horizontally.
    """
    skel = skeleton or default_skeleton()
    pts = soles(clip, skel)
    vel = np.linalg.norm(linear_velocity(pts, clip.fps)[..., :2], axis=-1)
    touching = (pts[..., 2] < height) & (vel < speed)
    return np.stack([touching[:, skel.sole_foot == f].any(axis=1) for f in (0, 1)], axis=1)


def hinge_angles(clip: MotionClip) -> np.ndarray:
    """``(T, 69)`` hinge angles (x, y, z per joint, ``conventions.JOINT_NAMES`` order)."""
    return hinges_of(clip.local_rot)


def hinges_of(local_rot: np.ndarray) -> np.ndarray:
    """``(T, 69)`` hinge angles of ``(T, 24, 4)`` local rotations (``hinge_angles`` without a clip)."""
    q = np.ascontiguousarray(local_rot, dtype=np.float64)
    out = np.empty((len(q), cv.NUM_JOINTS, 3))
    _hinges_kernel(q, out)
    return out.reshape(len(q), cv.NUM_DOF)


@numba.njit(cache=True, nogil=True)
def _hinges_kernel(local_rot, out):  # pragma: no cover - compiled
    """``rotations.quat_to_euler_xyz`` of every joint (rows 1 on) of ``(T, 24, 4)`` rotations into ``out``."""
    for t in range(len(local_rot)):
        for j in range(out.shape[1]):
            out[t, j] = rj.quat_to_euler_xyz(rj.quat(local_rot[t], j + 1))


def local_rot_from_hinges(angles: np.ndarray) -> np.ndarray:
    """``(T, 23, 4)`` joint rotations from ``(T, 69)`` hinge angles."""
    return rot.quat_from_euler_xyz(np.asarray(angles).reshape(-1, cv.NUM_JOINTS, 3))


def interpolate(
    times: np.ndarray, root_pos: np.ndarray, local_rot: np.ndarray, query: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample a motion given at increasing ``times`` (s) at ``query`` times (clamped to the range).

    Returns:
        ``(root (Q, 3), local_rot (Q, 24, 4), nearest (Q,))``: linear root, slerped rotations and
        the index of the nearest source frame (for per-frame labels such as masks).
    """
    query = np.clip(query, times[0], times[-1])
    if len(times) == 1:
        zeros = np.zeros(len(query), dtype=int)
        return root_pos[zeros], local_rot[zeros], zeros
    i0 = np.clip(np.searchsorted(times, query, side="right") - 1, 0, len(times) - 2)
    w = (query - times[i0]) / np.maximum(times[i0 + 1] - times[i0], 1e-12)
    root = root_pos[i0] * (1 - w)[:, None] + root_pos[i0 + 1] * w[:, None]
    local = rot.quat_slerp(local_rot[i0], local_rot[i0 + 1], np.repeat(w[:, None], local_rot.shape[1], 1))
    nearest = np.where(w < 0.5, i0, i0 + 1)
    return root, local, nearest


def resample(clip: MotionClip, fps: float = cv.CONTROL_HZ) -> MotionClip:
    """The clip at another frame rate: slerp for rotations, linear for the root.

    The duration is kept (the last output frame is at or before the last input frame).
    """
    if clip.num_frames == 1 or np.isclose(fps, clip.fps):
        return clip.replace(fps=float(fps))
    n = int(np.floor(clip.duration * fps + 1e-6)) + 1
    times = np.arange(clip.num_frames) / clip.fps
    root, local, nearest = interpolate(times, clip.root_pos, clip.local_rot, np.arange(n) / fps)
    mask = None if clip.mask is None else clip.mask[nearest]
    return clip.replace(fps=float(fps), root_pos=root, local_rot=local, mask=mask)


def mirror(clip: MotionClip, suffix: str = "_mirror") -> MotionClip:
    """Left/right mirror through the x-z plane.

    Sides swap; positions negate y; quaternions negate x and z (``R' = M R M``, ``M = diag(1, -1, 1)``).
    """
    swap = list(cv.MIRROR_BODIES)
    local = clip.local_rot[:, swap] * np.array([1.0, -1.0, 1.0, -1.0])
    root = clip.root_pos * np.array([1.0, -1.0, 1.0])
    mask = None if clip.mask is None else clip.mask[:, swap]
    return clip.replace(name=clip.name + suffix, root_pos=root, local_rot=local, mask=mask)


def ground_align(
    clip: MotionClip, skeleton: Skeleton | None = None, percentile: float = 20.0, per_frame: bool = False,
    smooth_s: float = 0.1, body_radius: float | None = None,
) -> MotionClip:
    """Shift the clip vertically so the ground is at z = 0.

    Args:
        clip: the clip.
        skeleton: the body the soles belong to.
        percentile: with ``per_frame=False`` one shift serves the whole clip: this percentile of
            the planted sole points' heights (flight phases ignored), or of every frame's lowest
            point when feet are rarely planted.
        per_frame: instead shift every frame so its lowest sole point is on the ground, low-pass
            filtered over ``smooth_s`` seconds. For motion that always keeps a foot down (walks):
            it removes the stance-foot bob that retargeting onto other leg proportions leaves.
        smooth_s: filter width (s) for ``per_frame``.
        body_radius: also count every joint, lowered by this radius (m), as a ground-touching
            point: for motion on hands, knees or the back (crawl, roll, getting up).
    """
    pts = soles(clip, skeleton)
    low = foot_metrics.lowest_point_height(pts)
    if body_radius is not None:
        pos, _ = fk(clip, skeleton)
        low = np.minimum(low, pos[..., 2].min(axis=-1) - body_radius)
    if per_frame:
        width = max(1, round(smooth_s * clip.fps))
        padded = np.pad(low, width, mode="wrap" if clip.loop else "edge")
        shift = np.convolve(padded, np.ones(2 * width + 1) / (2 * width + 1), mode="same")[width:-width]
    else:
        shift = np.full(clip.num_frames, _ground_height(clip, pts, low, percentile, body_radius is None))
    root = clip.root_pos.copy()
    root[:, 2] -= shift
    return clip.replace(root_pos=root)


def _ground_height(clip: MotionClip, pts: np.ndarray, low: np.ndarray, percentile: float, feet_only: bool) -> float:
    """Ground height under a clip.

    A low percentile of the lowest sole point over the frames where that point is planted
    (slower than 0.3 m/s), which ignores flight phases and swing-phase dips; over all frames when
    feet are rarely planted.
    """
    if feet_only and clip.num_frames >= 3:
        lowest = np.argmin(pts[..., 2], axis=1)
        speed = np.linalg.norm(linear_velocity(pts, clip.fps)[..., :2], axis=-1)
        planted = speed[np.arange(clip.num_frames), lowest] < 0.3
        if planted.mean() >= 0.1:
            return float(np.percentile(low[planted], percentile))
    return float(np.percentile(low, percentile))


def canonicalize(clip: MotionClip) -> MotionClip:
    """Move and turn the clip so its first frame is at x = y = 0 facing +x (z unchanged)."""
    yaw = rot.heading_angle(clip.local_rot[0, 0])
    turn = rot.quat_from_heading(-yaw)
    origin = clip.root_pos[0] * np.array([1.0, 1.0, 0.0])
    root = rot.quat_apply(turn, clip.root_pos - origin)
    local = clip.local_rot.copy()
    local[:, 0] = rot.quat_mul(turn, clip.local_rot[:, 0])
    return clip.replace(root_pos=root, local_rot=local)


def trim(clip: MotionClip, start: float = 0.0, end: float | None = None) -> MotionClip:
    """Frames between ``start`` and ``end`` seconds (inclusive of both ends' nearest frames).

    Raises:
        MotionError: if the window holds no frame.
    """
    i0 = round(start * clip.fps)
    i1 = clip.num_frames if end is None else round(end * clip.fps) + 1
    i0, i1 = max(i0, 0), min(i1, clip.num_frames)
    if i1 <= i0:
        raise MotionError(f"clip {clip.name!r}: trim window {start}-{end} s holds no frame")
    mask = None if clip.mask is None else clip.mask[i0:i1]
    return clip.replace(root_pos=clip.root_pos[i0:i1], local_rot=clip.local_rot[i0:i1], mask=mask, loop=False)


TRUNK = ("Pelvis", "Torso", "Spine", "Chest", "Neck", "Head")


def smooth_pops(clip: MotionClip, joints: tuple[str, ...] = TRUNK, min_step: float = 0.03, ratio: float = 4.0,
                half_window: int = 4, skeleton: Skeleton | None = None) -> MotionClip:  # fmt: skip
    """Spread single-frame rotation jumps of the source (seams, pops) over neighbouring frames.

    Only ``joints`` are examined (default the pelvis and spine chain, whose real motion is slow;
    limbs legitimately speed up from one frame to the next at foot strike or in a gesture). A
    joint's step from frame t to t+1 is a pop when it turns more than ``min_step`` rad and more
    than ``ratio`` times the mean of its two neighbouring steps (DeepMimic's ``humanoid3d_walk``
    turns the pelvis 0.12 rad in one frame at mid-cycle, ~5x the mean of its neighbours). The excess
    over the mean neighbouring step is taken out and eased back in over ``half_window`` frames on
    each side (half before, half after), so the pose path stays continuous. Bodies outside
    ``joints`` whose parent is smoothed keep their world rotation (a leg does not inherit the
    pelvis's correction). Returns the clip unchanged when there is no pop.
    """
    q = clip.local_rot.copy()
    n = len(q)
    if n < 4:
        return clip
    step = rot.quat_mul(q[1:], rot.quat_conjugate(q[:-1]))  # (T-1, J, 4), world-side for the root
    angle = rot.quat_angle(q[1:], q[:-1])  # (T-1, J)
    changed = False
    which = np.array([cv.BODY_INDEX[name] for name in joints], dtype=np.int64)
    for t in range(1, n - 2):
        a = angle[t, which]
        pops = which[(a > min_step) & (a > ratio * 0.5 * (angle[t - 1, which] + angle[t + 1, which]))]
        for j in pops:
            typical = rot.quat_slerp(step[t - 1, j], step[t + 1, j], 0.5)
            excess = rot.quat_mul(step[t, j], rot.quat_conjugate(typical))  # q[t+1] = excess ⊗ typical ⊗ q[t]
            ident = rot.quat_identity()
            for k in range(max(0, t - half_window + 1), min(n, t + half_window + 1)):
                # frames up to t take on a growing share of the jump, frames after t give up theirs
                u = (k - (t - half_window)) / (2 * half_window)  # 1/(2w) ... 1
                share = u if k <= t else u - 1.0
                part = rot.quat_slerp(ident, excess, abs(share))
                q[k, j] = rot.quat_mul(part if share > 0 else rot.quat_conjugate(part), q[k, j])
            changed = True
    if not changed:
        return clip
    q = rot.quat_normalize(q)
    skel = skeleton or default_skeleton()
    _, before = forward_kinematics(clip.local_rot, clip.root_pos, skel)
    _, after = forward_kinematics(q, clip.root_pos, skel)
    for j in range(1, cv.NUM_BODIES):
        p = cv.PARENTS[j]
        if j not in which and p in which:
            q[:, j] = rot.quat_mul(rot.quat_conjugate(after[:, p]), before[:, j])
    return clip.replace(local_rot=q)


def loop(clip: MotionClip, cycles: int) -> MotionClip:
    """Repeat a cyclic clip ``cycles`` times; each cycle starts where the previous ended.

    The last frame of a cycle is taken as the first of the next (DeepMimic's convention), so the
    root's displacement and heading change over one cycle are carried on.
    """
    if cycles < 1:
        raise MotionError(f"clip {clip.name!r}: cycles must be >= 1, got {cycles}")
    if clip.num_frames < 2:
        raise MotionError(f"clip {clip.name!r}: cannot loop a single frame")
    roots, rots = [clip.root_pos], [clip.local_rot]
    for _ in range(cycles - 1):
        prev_root, prev_rot = roots[-1], rots[-1]
        # turn and move a copy so that its first frame lands on the previous cycle's last frame
        dyaw = rot.heading_angle(prev_rot[-1, 0]) - rot.heading_angle(clip.local_rot[0, 0])
        turn = rot.quat_from_heading(np.asarray(dyaw))
        flat = np.array([1.0, 1.0, 0.0])
        offset = rot.quat_apply(turn, (clip.root_pos - clip.root_pos[0]) * flat)
        new_root = prev_root[-1] * flat + offset + clip.root_pos * np.array([0.0, 0.0, 1.0])
        new_rot = clip.local_rot.copy()
        new_rot[:, 0] = rot.quat_mul(turn, clip.local_rot[:, 0])
        roots.append(new_root[1:])
        rots.append(new_rot[1:])
    mask = None if clip.mask is None else np.concatenate([clip.mask] + [clip.mask[1:]] * (cycles - 1))
    return clip.replace(root_pos=np.concatenate(roots), local_rot=np.concatenate(rots), mask=mask)


def quality(clip: MotionClip, skeleton: Skeleton | None = None) -> dict[str, float]:
    """Figures a user checks after an import (the ``motion import --json`` payload)."""
    pts = soles(clip, skeleton)
    speed = np.linalg.norm(linear_velocity(clip.root_pos[:, :2], clip.fps), axis=-1)
    low = foot_metrics.lowest_point_height(pts)
    return {
        "frames": clip.num_frames,
        "fps": clip.fps,
        "duration_s": round(clip.duration, 4),
        "mean_root_speed_mps": round(float(speed.mean()), 4),
        "median_lowest_foot_m": round(float(np.median(low)), 4),
        "foot_skating": round(foot_metrics.foot_skate_mm(pts), 3),
        "penetration_mm": round(foot_metrics.penetration_mm(pts), 3),
    }


def to_qpos(clip: MotionClip) -> np.ndarray:
    """``(T, 76)`` MuJoCo qpos of the humanoid: root position, root quaternion, 69 hinge angles."""
    return np.concatenate([clip.root_pos, clip.local_rot[:, 0], hinge_angles(clip)], axis=1)
