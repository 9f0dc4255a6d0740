"""Leg inverse kinematics on our skeleton (two bones: hip → knee → ankle).

Used by retargeting (to keep the source's foot paths on a body with other leg proportions, which
is what stops stance feet from sliding) and by the planner (to put feet on steps and slopes).
The foot's world orientation is kept; only hip and knee rotations change, and the knee only
about its flexion hinge (local y), so the result stays inside the knee's anatomical range.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations_jit as rj
from pacer_plus_core.motion.skeleton import LEG_BODIES, Skeleton, default_skeleton, forward_kinematics

_REACH = 0.999  # never ask for a fully straight knee: the solution is singular there


_LEG_PARENTS = np.array(cv.PARENTS[:LEG_BODIES], dtype=np.int64)
_LEG_JOINTS = np.array([[cv.BODY_INDEX[f"{side}_{part}"] for part in ("Hip", "Knee", "Ankle", "Toe")]
                        for side in "LR"])  # fmt: skip
"""Hip, knee, ankle and toe body of the left (row 0) and the right leg."""


@numba.njit(cache=True, nogil=True)
def _rotation_between(a, b):  # pragma: no cover - compiled
    """The shortest-arc quaternion turning direction ``a`` onto ``b``."""
    a, b = rj.unit(a), rj.unit(b)
    axis = rj.cross(a, b)
    s = rj.norm(axis)
    angle = math.atan2(s, rj.dot(a, b))
    if s > 1e-9:
        m = max(s, 1e-12)
        return rj.quat_from_axis_angle((axis[0] / m * angle, axis[1] / m * angle, axis[2] / m * angle))
    return (1.0, 0.0, 0.0, 0.0)


@numba.njit(cache=True, nogil=True)
def _knee_flexion_for_distance(hip, knee, ankle, axis, target_dist, flexion):  # pragma: no cover - compiled
    """Extra rotation of the shank about the knee's flexion ``axis`` giving |hip - ankle| = target.

    Searched over total flexion in [0, 0.95 pi] (``flexion`` is the current value), where the
    hip-ankle distance falls monotonically; this never picks the hyperextended mirror solution a
    free root-finder can land on near a straight knee, which would flip the knee between frames.
    Closed form: turning the shank ``s`` by ``d`` about the unit ``axis`` gives
    ``|hip - ankle|^2 = A + B cos d + C sin d``, solved for ``d``; a target out of that range
    gives the nearer end of it.
    """
    lo = -flexion  # total flexion 0
    hi = np.pi * 0.95 - flexion
    u = rj.unit(axis)
    s = rj.sub(ankle, knee)
    s_par = rj.scaled(u, rj.dot(s, u))
    s_perp = rj.sub(s, s_par)
    w = rj.cross(u, s_perp)
    base = rj.add(rj.sub(knee, hip), s_par)
    a = rj.dot(base, base) + rj.dot(s_perp, s_perp)
    b = 2.0 * rj.dot(base, s_perp)
    c = 2.0 * rj.dot(base, w)
    r, phi = math.hypot(b, c), math.atan2(c, b)
    turn = math.acos(min(max((target_dist**2 - a) / max(r, 1e-12), -1.0), 1.0))
    inside = math.inf
    for cand in (phi + turn, phi - turn):
        cand = lo + (cand - lo) % (2.0 * np.pi)  # into [lo, lo + 2 pi)
        if cand <= hi:
            inside = min(inside, cand)
    t2 = target_dist**2
    if t2 >= a + b * math.cos(lo) + c * math.sin(lo):
        return lo
    if t2 <= a + b * math.cos(hi) + c * math.sin(hi):
        return hi
    return inside if math.isfinite(inside) else hi


@numba.njit(cache=True, nogil=True)
def _leg_ik_kernel(pos, glob, targets, feet, use_feet, joints, lengths, parents, out):  # pragma: no cover
    """Both legs of every frame: ``leg_ik``'s solution into ``out`` (``(T, 24, 4)``, a copy of the input)."""
    for t in range(pos.shape[0]):
        for side in range(2):
            h, k, a, toe = joints[side, 0], joints[side, 1], joints[side, 2], joints[side, 3]
            thigh, shank = lengths[side, 0], lengths[side, 1]
            target = rj.vec(targets[t], side)
            p_h, p_k, p_a = rj.vec(pos[t], h), rj.vec(pos[t], k), rj.vec(pos[t], a)
            g_h, g_k = rj.quat(glob[t], h), rj.quat(glob[t], k)
            to_target = rj.sub(target, p_h)
            dist = min(max(rj.norm(to_target), abs(thigh - shank) + 1e-3), _REACH * (thigh + shank))
            axis = rj.quat_apply(g_k, (0.0, 1.0, 0.0))  # the knee's flexion hinge
            flexion = rj.quat_to_euler_xyz(rj.quat_mul(rj.quat_conjugate(g_h), g_k))[1]
            delta = _knee_flexion_for_distance(p_h, p_k, p_a, axis, dist, flexion)
            q_knee = rj.quat_from_axis_angle(rj.scaled(axis, delta))
            ankle_new = rj.add(p_k, rj.quat_apply(q_knee, rj.sub(p_a, p_k)))
            q_hip = _rotation_between(rj.sub(ankle_new, p_h), to_target)
            g_h = rj.quat_mul(q_hip, g_h)
            g_k = rj.quat_mul(q_hip, rj.quat_mul(q_knee, g_k))
            if use_feet:
                foot = rj.quat(feet[t], side)
                extra = rj.quat_mul(foot, rj.quat_conjugate(rj.quat(glob[t], a)))
                line = rj.unit(to_target)
                # the vertical part of the foot's extra turn, about the hip-target line
                q_twist = rj.quat_from_axis_angle(rj.scaled(line, rj.quat_to_axis_angle(extra)[2] * line[2]))
                g_h = rj.quat_mul(q_twist, g_h)
                g_k = rj.quat_mul(q_twist, g_k)
                glob[t, toe] = rj.quat_mul(extra, rj.quat(glob[t], toe))
                glob[t, a] = foot
            # otherwise glob[t, a] (the foot) keeps its animated world orientation
            glob[t, h], glob[t, k] = g_h, g_k
        for j in range(1, glob.shape[1]):
            out[t, j] = rj.quat_mul(rj.quat_conjugate(rj.quat(glob[t], parents[j])), rj.quat(glob[t], j))


def leg_ik(
    local_rot: np.ndarray,
    root_pos: np.ndarray,
    ankle_targets: np.ndarray,
    skeleton: Skeleton | None = None,
    foot_rotations: np.ndarray | None = None,
) -> np.ndarray:
    """Rotate hips and knees so each ankle joint reaches its target; foot orientation is kept.

    Args:
        local_rot: ``(T, 24, 4)`` clip rotations (row 0: root).
        root_pos: ``(T, 3)`` pelvis positions.
        ankle_targets: ``(T, 2, 3)`` world targets of the left and right ankle joints; targets out
            of reach are pulled in along the hip-target line.
        skeleton: the body.
        foot_rotations: optional ``(T, 2, 4)`` world rotations for the feet (default: as animated).
            The toe turns with its foot, and the leg twists about the hip-ankle line by the foot's
            extra yaw, so the knee keeps pointing over the foot (the ankle stays on its target).

    Returns:
        New ``(T, 24, 4)`` local rotations.
    """
    skel = skeleton or default_skeleton()
    pos, glob = forward_kinematics(local_rot, root_pos, skel, bodies=LEG_BODIES)  # only the legs change
    lengths = np.linalg.norm(skel.offsets[_LEG_JOINTS[:, 1:3]], axis=-1)  # (2, (thigh, shank))
    out = np.array(local_rot, dtype=np.float64, copy=True)
    targets = np.ascontiguousarray(ankle_targets, dtype=np.float64)
    use_feet = foot_rotations is not None
    feet = np.ascontiguousarray(foot_rotations, dtype=np.float64) if use_feet else np.zeros((0, 2, 4))
    _leg_ik_kernel(pos, glob, targets, feet, use_feet, _LEG_JOINTS, lengths, _LEG_PARENTS, out)
    return out
