"""Foot locking and terrain placement: planted feet stay put, every foot lands on the terrain.

Motion matching blends poses at transitions and corrects the root toward the path; both would
drag a planted foot along the ground. Here each foot that the source clip marks as planted is
pinned where it touched down (released smoothly when it lifts, or re-pinned if the pose drifts too
far), its height is put on the highest terrain under its soles, and leg IK (``motion.ik.leg_ik``)
bends hip and knee to reach the target. Optionally (``FootLockConfig.hold_heading``) a planted foot also keeps
the heading it touched down with: the planner turns the body on curves by rotating the root,
which otherwise pivots the stance foot about its ankle (the toes sweep over the ground); the leg
twists at the hip instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.ik import leg_ik
from pacer_plus_core.motion.skeleton import LEG_BODIES, default_skeleton, forward_kinematics, sole_positions

_ANKLES = (cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"])
_TOES = (cv.BODY_INDEX["L_Toe"], cv.BODY_INDEX["R_Toe"])


@dataclass(frozen=True)
class FootLockConfig:
    """Foot-locking settings.

    Attributes:
        release_frames: frames over which a released foot eases back to the animated path.
        max_drift: re-pin a planted foot when the animation has moved this far from the pin (m).
        hold_heading: a planted foot keeps its touch-down heading (``lock_yaws``). Off by default:
            it removes the stance pivot (up to 0.08 rad per frame on curves) but every policy so
            far was trained on the pivoting references, and with it the best one fell earlier on
            the suite's walks (``training/lab/LOG.md``, 2026-12-15).
        footprint: a foot's height is put on the highest terrain under any of its sole points (and
            its ankle), not only under the ankle; swing feet rise to it over ``ramp_frames`` before
            and after (planted feet are not ramped). Without it a toe crossing a curb edge sat up to
            10 cm inside the curb and a swing ankle jumped the curb's height in one frame.
        ramp_frames: frames over which a swing foot's support height is ramped (linearly).
        max_penetration: with ``footprint``, after the legs are solved a foot whose sole is still
            more than this far (m) inside the terrain is lifted by the difference (held over
            ``ramp_frames`` on either side, tapered) and the legs solved again. It catches a foot
            planted across a curb edge that pivots into the curb at toe-off (51 mm at 0.7 m/s
            before).
        stance_frames: where both feet stay planted for at least this many frames (a pedestrian
            standing), the root follows the pinned feet (``stance_shift``): it keeps the pose's own
            place over its feet instead of the one the walk left it at: without it a pedestrian
            that stops stands with its pelvis 10-12 cm further forward over its feet than the idle
            clip (the walk pinned the feet behind the root), a lean neither the PD alone nor the
            policy holds. 0: off.
        stance_ease: frames over which the shift eases in after both feet are down (and out before
            one lifts, over at most half the stand).

    Chosen with ``benchmarks/bench_planner.py`` (skating ratio to the source clips on seeds 0–19 /
    100–119): 6 frames / 0.12 m 1.55 / 1.59; 12 / 0.12 1.49; 6 / 0.25 1.53; **12 / 0.25 1.46 / 1.47**;
    16 / 0.25 1.48 / 1.48; 20 / 0.2 1.72 / 1.66. Root error and the largest joint acceleration
    (986 → 988 rad/s²) were unchanged.
    """

    release_frames: int = 12
    max_drift: float = 0.25
    hold_heading: bool = False
    footprint: bool = True
    ramp_frames: int = 5
    max_penetration: float = 0.005
    stance_frames: int = 10
    stance_ease: int = 15


def lock_targets(
    ankles: np.ndarray,
    toes: np.ndarray,
    contacts: np.ndarray,
    cfg: FootLockConfig = FootLockConfig(),
) -> np.ndarray:
    """Ankle targets ``(T, 2, 3)`` that keep planted joints where they touched down.

    While the ankle is planted it is pinned; once only the toe (ball) is planted the toe is pinned
    and the ankle rolls around it as animated (heel-off); after toe-off the target eases back to
    the animation over ``release_frames``. A pin is renewed if the animation drifts ``max_drift``
    away from it.

    Args:
        ankles: ``(T, 2, 3)`` animated ankle joints.
        toes: ``(T, 2, 3)`` animated toe joints.
        contacts: ``(T, 2, 2)`` [frame, foot, (ankle, toe)] planted.
        cfg: settings.
    """
    out = np.array(ankles, dtype=np.float64, copy=True)
    _lock_kernel(out, np.ascontiguousarray(toes, dtype=np.float64), np.ascontiguousarray(contacts, dtype=np.bool_),
                 cfg.release_frames, cfg.max_drift)  # fmt: skip
    return out


@numba.njit(cache=True, nogil=True)
def _lock_kernel(out, toes, planted, release_frames, max_drift):  # pragma: no cover - compiled
    """``lock_targets`` frame by frame: ``out`` holds the animated ankles and becomes the targets."""
    for foot in range(2):
        pin_kind = 0  # 0: no pin, 1: the ankle's, 2: the toe's
        pin = (0.0, 0.0, 0.0)
        release = 0
        offset = (0.0, 0.0, 0.0)  # target - animation at the last pinned frame
        for t in range(out.shape[0]):
            a = (out[t, foot, 0], out[t, foot, 1], out[t, foot, 2])
            toe = (toes[t, foot, 0], toes[t, foot, 1], toes[t, foot, 2])
            kind = 1 if planted[t, foot, 0] else 2 if planted[t, foot, 1] else 0
            if kind == 0:
                pin_kind = 0
                if release > 0:
                    e = _ease(release, release_frames)
                    out[t, foot] = (a[0] + offset[0] * e, a[1] + offset[1] * e, a[2] + offset[2] * e)
                    release -= 1
                continue
            joint = a if kind == 1 else toe
            if pin_kind != kind or math.hypot(joint[0] - pin[0], joint[1] - pin[1]) > max_drift:
                # a new pin starts where the (possibly already pinned) foot is now shown
                o = offset if release or pin_kind != 0 else (0.0, 0.0, 0.0)
                shown = (a[0] + o[0], a[1] + o[1], a[2] + o[2])
                pin = shown if kind == 1 else (shown[0] + (toe[0] - a[0]), shown[1] + (toe[1] - a[1]),
                                               shown[2] + (toe[2] - a[2]))  # fmt: skip
                pin_kind = kind
            target = pin if kind == 1 else (pin[0] + (a[0] - toe[0]), pin[1] + (a[1] - toe[1]),
                                            pin[2] + (a[2] - toe[2]))  # fmt: skip
            # never above the animated foot: a pin made while a blend still held the foot in the air
            # (walk -> idle) kept a standing foot up to 7 cm above the ground (2026-12-18)
            target = (target[0], target[1], min(target[2], a[2]))
            out[t, foot] = target
            offset = (target[0] - a[0], target[1] - a[1], target[2] - a[2])
            release = release_frames


def _smoothstep(u):
    """``3u^2 - 2u^3`` for ``u`` in [0, 1] (a number or an array)."""
    return u * u * (3 - 2 * u)


@numba.njit(cache=True)
def _ease(release: int, frames: int) -> float:
    """Weight left of a released offset, ``release`` frames before it is gone (``_smoothstep``)."""
    u = 1.0 - release / (frames + 1)
    return 1.0 - u * u * (3 - 2 * u)


def lock_yaws(yaws: np.ndarray, planted: np.ndarray, cfg: FootLockConfig = FootLockConfig()) -> np.ndarray:
    """Heading corrections ``(T, 2)`` (rad, to add) that hold a planted foot's heading.

    From touch-down (heel or ball) to lift-off each foot keeps the heading it was shown with at
    touch-down; after lift-off the correction eases out over ``release_frames``.

    Args:
        yaws: ``(T, 2)`` animated foot headings.
        planted: ``(T, 2)`` any part of the foot planted.
        cfg: settings.
    """
    out = np.zeros_like(yaws)
    for foot in (0, 1):
        pin, offset, release = None, 0.0, 0
        for t in range(len(yaws)):
            y = float(yaws[t, foot])
            if not planted[t, foot]:
                pin = None
                if release > 0:
                    out[t, foot] = offset * _ease(release, cfg.release_frames)
                    release -= 1
                continue
            if pin is None:
                pin = y + (offset * _ease(release, cfg.release_frames) if release else 0.0)
            offset = float((pin - y + np.pi) % (2 * np.pi) - np.pi)
            out[t, foot] = offset
            release = cfg.release_frames
    return out


def support_heights(soles: np.ndarray, ankles: np.ndarray, height_fn, planted: np.ndarray | None,
                    ramp_frames: int) -> np.ndarray:  # fmt: skip
    """``(T, 2)`` terrain height each foot stands on: the highest under its sole points or ankle.

    ``soles`` ``(T, K, 3)`` are the animated sole points (``sole_positions``). Swing frames take
    the largest of the neighbouring frames' heights tapered linearly over ``ramp_frames`` (so a
    swing foot rises before its toe reaches a step and comes down after its heel leaves one);
    ``planted`` ``(T, 2)`` frames keep their own height (a foot that lands after stepping down is
    not left floating).
    """
    skel = default_skeleton()
    t, k = soles.shape[:2]
    h = np.asarray(height_fn(soles[..., :2].reshape(-1, 2)), dtype=np.float64).reshape(t, k)
    under = np.asarray(height_fn(ankles[..., :2].reshape(-1, 2)), dtype=np.float64).reshape(t, 2)
    raw = np.stack([np.maximum(h[:, skel.sole_foot == f].max(axis=1), under[:, f]) for f in (0, 1)], axis=1)
    out = raw.copy()
    for step in range(1, min(ramp_frames, t - 1) + 1):
        w = 1.0 - step / (ramp_frames + 1)
        ahead = np.concatenate([raw[step:], np.repeat(raw[-1:], step, axis=0)])
        behind = np.concatenate([np.repeat(raw[:1], step, axis=0), raw[:-step]])
        out = np.maximum(out, np.maximum(raw + w * (ahead - raw), raw + w * (behind - raw)))
    return out if planted is None else np.where(planted, raw, out)


def place_feet(
    local_rot: np.ndarray,
    root_pos: np.ndarray,
    contacts: np.ndarray | None,
    height_fn=None,
    cfg: FootLockConfig = FootLockConfig(),
    clearance: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Lock planted feet and put feet and root on the terrain.

    Args:
        local_rot: ``(T, 24, 4)`` planned rotations.
        root_pos: ``(T, 3)`` planned root on flat ground (z is height above the ground).
        contacts: ``(T, 2)`` planted feet, or None to skip locking.
        height_fn: terrain height of world xy, or None for flat ground at z = 0.
        cfg: settings.
        clearance: ``(T, 2)`` height of each foot's lowest sole point above the ground in the source
            frames; a swing foot is lifted (via its ankle) so it is never shown lower, a planted
            foot is put exactly at it. Blending two leg poses at a transition can lower a swinging
            foot below either pose (this keeps the source's toe clearance) and hold a planted one
            above the ground (2-7 cm for a standing pedestrian).

    Returns:
        ``(local_rot, root_pos)`` with legs re-solved and the root lifted onto the terrain.
    """
    root = root_pos.copy()
    planted = None if contacts is None else contacts.any(axis=-1)  # (T, 2) any part of the foot down
    ground_root = np.zeros(len(root))
    if height_fn is not None:
        # the pelvis follows the terrain smoothed over ~0.3 s, so steps do not jerk the body
        raw = np.asarray(height_fn(root[:, :2]), dtype=np.float64)
        k = 5
        padded = np.pad(raw, k, mode="edge")
        ground_root = np.convolve(padded, np.ones(2 * k + 1) / (2 * k + 1), mode="same")[k:-k]
        root[:, 2] += ground_root
    pos, grot = forward_kinematics(local_rot, root, bodies=LEG_BODIES)
    ankles = pos[:, list(_ANKLES)].copy()
    soles = sole_positions(pos, grot)  # where the animated feet are, before any lift
    if clearance is not None:
        skel = default_skeleton()
        heights = soles[..., 2] - ground_root[:, None]
        lowest = np.stack([heights[:, skel.sole_foot == f].min(axis=1) for f in (0, 1)], axis=1)
        # a swing foot is only lifted to the source's clearance; a planted foot is put at it, up or
        # down (a blended pose can hold a planted foot above the ground as well as below it)
        up = np.maximum(clearance - lowest, 0.0)
        ankles[..., 2] += up if planted is None else np.where(planted, clearance - lowest, up)
    if height_fn is not None:
        # an ankle keeps its height above the ground, now measured from the terrain under the foot
        if cfg.footprint:
            under = support_heights(soles, ankles, height_fn, planted, cfg.ramp_frames)
        else:
            under = np.asarray(height_fn(ankles[..., :2]), dtype=np.float64)
        ankles[..., 2] += under - ground_root[:, None]
    if contacts is None:
        targets, feet = ankles, None
    else:
        toes = pos[:, list(_TOES)] + (ankles - pos[:, list(_ANKLES)])  # same terrain lift as the ankle
        targets = lock_targets(ankles, toes, contacts, cfg)
        shift = stance_shift(targets, ankles, planted, cfg)
        root[:, :2] += shift
        feet = None
        if cfg.hold_heading:
            animated = grot[:, list(_ANKLES)]
            turn = lock_yaws(rot.heading_angle(animated), planted, cfg)
            feet = rot.quat_mul(rot.quat_from_heading(turn), animated)
    out = leg_ik(local_rot, root, targets, foot_rotations=feet)
    if contacts is not None:
        drop = _reach_drop(out, root, targets, planted, cfg.ramp_frames)
        rows = np.flatnonzero(drop > 0.0)
        if len(rows):  # the root comes down to where the planted legs reach their targets
            root[rows, 2] -= drop[rows]
            out[rows] = leg_ik(local_rot[rows], root[rows], targets[rows],
                               foot_rotations=None if feet is None else feet[rows])  # fmt: skip
    if cfg.footprint:
        ground = height_fn if height_fn is not None else (lambda xy: np.zeros(np.shape(xy)[:-1]))
        pos, grot = forward_kinematics(out, root, bodies=LEG_BODIES)
        lift = sole_lift(pos, grot, ground, cfg.max_penetration, cfg.ramp_frames)
        rows = np.flatnonzero(lift.any(axis=1))
        if len(rows):  # solve again only the frames that move
            # from where the ankle is: a target out of the leg's reach is below it, and lifting only
            # the target left the stretched leg, and a toe-off's sole, where it was
            lifted = targets[rows].copy()
            lifted[..., 2] = np.maximum(lifted[..., 2], pos[rows][:, list(_ANKLES), 2]) + lift[rows]
            out[rows] = leg_ik(local_rot[rows], root[rows], lifted, foot_rotations=None if feet is None else feet[rows])
    return out, root


def stance_shift(targets: np.ndarray, ankles: np.ndarray, planted: np.ndarray, cfg: FootLockConfig) -> np.ndarray:
    """``(T, 2)`` root displacement (m) that puts a standing body's pelvis over its pinned feet as animated.

    Over every run of at least ``cfg.stance_frames`` frames with both feet planted, the root moves
    by the mean of the two feet's pin offsets (pinned minus animated ankle, horizontal), eased in
    over ``cfg.stance_ease`` frames from the run's start and out over as many before its end (at
    most half the run each way). Walking double support is shorter and is left alone.
    """
    t = len(targets)
    out = np.zeros((t, 2))
    if cfg.stance_frames <= 0:
        return out
    both = planted.all(axis=1)
    offset = (targets[..., :2] - ankles[..., :2]).mean(axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], both.astype(np.int8), [0]])))
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        n = end - start
        if n < cfg.stance_frames:
            continue
        k = np.arange(n)
        ease = max(min(cfg.stance_ease, n // 2), 1)
        u_in = np.clip((k + 1) / ease, 0.0, 1.0)
        u_out = np.clip((n - k) / ease, 0.0, 1.0) if end < t else np.ones(n)  # a plan's last stand stays
        u = np.minimum(u_in, u_out)
        out[start:end] = _smoothstep(u)[:, None] * offset[start:end]
    return out


REACH_TOLERANCE = 0.002
"""m: a planted ankle this far above its target (the leg straight, the root too high for the
shown pose) lowers the root (``_reach_drop``)."""


def _reach_drop(local_rot: np.ndarray, root_pos: np.ndarray, targets: np.ndarray, planted: np.ndarray,
                frames: int) -> np.ndarray:  # fmt: skip
    """``(T,)`` how far (m) to lower the root so that every planted ankle reaches its target.

    A blended pose can hold the pelvis higher than its planted legs reach: the IK straightens the
    leg and the foot stays above the ground (a standing pedestrian floated 2-7 cm before session
    17). The largest shortfall of a planted foot is held over ``frames`` frames before and after,
    tapered linearly, so the root moves smoothly.
    """
    pos, _ = forward_kinematics(local_rot, root_pos, bodies=LEG_BODIES)
    short = np.where(planted, pos[:, list(_ANKLES), 2] - targets[..., 2], 0.0).max(axis=1)
    return _held_tapered(np.where(short > REACH_TOLERANCE, short, 0.0), frames)


def sole_lift(pos: np.ndarray, grot: np.ndarray, height_fn, tolerance: float, frames: int) -> np.ndarray:
    """``(T, 2)`` lift (m) that takes each foot's sole out of the terrain where it is more than ``tolerance`` in.

    ``pos``, ``grot``: the pose's global joint positions and rotations (``forward_kinematics``).
    Each frame's depth is held over ``frames`` frames before and after, tapered linearly, so the
    lifted foot moves smoothly.
    """
    skel = default_skeleton()
    soles = sole_positions(pos, grot)
    t, k = soles.shape[:2]
    depth = np.asarray(height_fn(soles[..., :2].reshape(-1, 2)), dtype=np.float64).reshape(t, k) - soles[..., 2]
    raw = np.stack([depth[:, skel.sole_foot == f].max(axis=1) for f in (0, 1)], axis=1)
    return _held_tapered(np.where(raw > tolerance, raw, 0.0), frames)


def _held_tapered(raw: np.ndarray, frames: int) -> np.ndarray:
    """Each frame's value (along axis 0) held over ``frames`` frames before and after, tapered linearly."""
    out = raw.copy()
    for step in range(1, min(frames, len(raw) - 1) + 1):
        w = 1.0 - step / (frames + 1)
        pad = np.zeros((step, *raw.shape[1:]))
        ahead = np.concatenate([raw[step:], pad])
        behind = np.concatenate([pad, raw[:-step]])
        out = np.maximum(out, w * np.maximum(ahead, behind))
    return out

