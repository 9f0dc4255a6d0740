"""Leg inverse kinematics on our skeleton (two bones: hip → knee → ankle).

Used by retargeting (to keep the source's foot paths on a body with other leg proportions, which
is what stops stance feet from sliding) and by the planner (to put feet on steps and slopes).
The foot's world orientation is kept; only hip and knee rotations change, and the knee only
about its flexion hinge (local y), so the result stays inside the knee's anatomical range.
"""

from __future__ import annotations

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.skeleton import LEG_BODIES, Skeleton, default_skeleton, forward_kinematics

LEGS = (("L_Hip", "L_Knee", "L_Ankle"), ("R_Hip", "R_Knee", "R_Ankle"))
_REACH = 0.999  # never ask for a fully straight knee: the solution is singular there


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest-arc quaternions ``(T, 4)`` turning directions ``a`` onto ``b`` (``(T, 3)``)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.arctan2(s, np.sum(a * b, axis=-1, keepdims=True))
    return rot.quat_from_axis_angle(np.where(s > 1e-9, axis / np.maximum(s, 1e-12) * angle, 0.0))


def _knee_flexion_for_distance(hip, knee, ankle, axis, target_dist, flexion):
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
    u = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    s = ankle - knee
    s_par = np.sum(s * u, axis=-1, keepdims=True) * u
    s_perp = s - s_par
    w = np.cross(u, s_perp)
    base = knee - hip + s_par
    a = np.sum(base**2, axis=-1) + np.sum(s_perp**2, axis=-1)
    b = 2.0 * np.sum(base * s_perp, axis=-1)
    c = 2.0 * np.sum(base * w, axis=-1)

    def dist2(d):
        return a + b * np.cos(d) + c * np.sin(d)

    r, phi = np.hypot(b, c), np.arctan2(c, b)
    turn = np.arccos(np.clip((target_dist**2 - a) / np.maximum(r, 1e-12), -1.0, 1.0))
    cands = np.stack([phi + turn, phi - turn], axis=-1)
    cands = lo[..., None] + np.mod(cands - lo[..., None], 2.0 * np.pi)  # into [lo, lo + 2 pi)
    inside = np.where(cands <= hi[..., None], cands, np.inf).min(axis=-1)
    t2 = target_dist**2
    return np.where(t2 >= dist2(lo), lo, np.where(t2 <= dist2(hi), hi, np.where(np.isfinite(inside), inside, hi)))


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
    h, k, a, toe = (np.array([cv.BODY_INDEX[n.replace("Ankle", part)] for n in (LEGS[0][2], LEGS[1][2])])
                    for part in ("Hip", "Knee", "Ankle", "Toe"))  # fmt: skip
    # both legs at once: (T, 2, ...) arrays, side second
    thigh, shank = np.linalg.norm(skel.offsets[k], axis=-1), np.linalg.norm(skel.offsets[a], axis=-1)
    target = ankle_targets
    p_h, p_k, p_a = pos[:, h], pos[:, k], pos[:, a]
    g_h, g_k = glob[:, h], glob[:, k]
    dist = np.clip(np.linalg.norm(target - p_h, axis=-1), abs(thigh - shank) + 1e-3, _REACH * (thigh + shank))
    axis = rot.quat_apply(g_k, np.array([0.0, 1.0, 0.0]))  # the knee's flexion hinge
    flexion = rot.quat_to_euler_xyz(rot.quat_mul(rot.quat_conjugate(g_h), g_k))[..., 1]
    delta = _knee_flexion_for_distance(p_h, p_k, p_a, axis, dist, flexion)
    q_knee = rot.quat_from_axis_angle(axis * delta[..., None])
    ankle_new = p_k + rot.quat_apply(q_knee, p_a - p_k)
    q_hip = _rotation_between(ankle_new - p_h, target - p_h)
    g_h = rot.quat_mul(q_hip, g_h)
    g_k = rot.quat_mul(q_hip, rot.quat_mul(q_knee, g_k))
    if foot_rotations is not None:
        extra = rot.quat_mul(foot_rotations, rot.quat_conjugate(glob[:, a]))
        line = target - p_h
        line /= np.linalg.norm(line, axis=-1, keepdims=True)
        # the vertical part of the foot's extra turn, about the hip-target line
        twist = rot.quat_to_axis_angle(extra)[..., 2:3] * line[..., 2:3] * line
        q_twist = rot.quat_from_axis_angle(twist)
        g_h = rot.quat_mul(q_twist, g_h)
        g_k = rot.quat_mul(q_twist, g_k)
        glob[:, toe] = rot.quat_mul(extra, glob[:, toe])
        glob[:, a] = foot_rotations
    # otherwise glob[:, a] (the foot) keeps its animated world orientation
    glob[:, h], glob[:, k] = g_h, g_k
    out = local_rot.copy()
    legs = np.arange(1, LEG_BODIES)
    parents = np.array(cv.PARENTS)[legs]
    out[:, legs] = rot.quat_mul(rot.quat_conjugate(glob[:, parents]), glob[:, legs])
    return out
