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
from pacer_plus_core.motion.skeleton import Skeleton, default_skeleton, forward_kinematics, global_to_local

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


def _knee_flexion_for_distance(hip, knee, ankle, axis, target_dist, flexion, iterations=24):
    """Extra rotation of the shank about the knee's flexion ``axis`` giving |hip - ankle| = target.

    Bisection over total flexion in [0, pi] (``flexion`` is the current value), where the
    hip-ankle distance falls monotonically; this never picks the hyperextended mirror solution a
    free root-finder can land on near a straight knee, which would flip the knee between frames.
    """
    shank = ankle - knee

    def dist(delta):
        turned = rot.quat_apply(rot.quat_from_axis_angle(axis * delta[:, None]), shank)
        return np.linalg.norm(knee + turned - hip, axis=-1)

    lo = -flexion  # total flexion 0
    hi = np.pi * 0.95 - flexion
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        too_far = dist(mid) > target_dist  # still too long: bend more
        lo = np.where(too_far, mid, lo)
        hi = np.where(too_far, hi, mid)
    return 0.5 * (lo + hi)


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
    pos, glob = forward_kinematics(local_rot, root_pos, skel)
    glob = glob.copy()
    for side, (hip_n, knee_n, ankle_n) in enumerate(LEGS):
        h, k, a = cv.BODY_INDEX[hip_n], cv.BODY_INDEX[knee_n], cv.BODY_INDEX[ankle_n]
        thigh, shank = np.linalg.norm(skel.offsets[k]), np.linalg.norm(skel.offsets[a])
        target = ankle_targets[:, side]
        dist = np.clip(np.linalg.norm(target - pos[:, h], axis=-1), abs(thigh - shank) + 1e-3, _REACH * (thigh + shank))
        axis = rot.quat_apply(glob[:, k], np.array([0.0, 1.0, 0.0]))  # the knee's flexion hinge
        flexion = rot.quat_to_euler_xyz(rot.quat_mul(rot.quat_conjugate(glob[:, h]), glob[:, k]))[:, 1]
        delta = _knee_flexion_for_distance(pos[:, h], pos[:, k], pos[:, a], axis, dist, flexion)
        q_knee = rot.quat_from_axis_angle(axis * delta[:, None])
        ankle_new = pos[:, k] + rot.quat_apply(q_knee, pos[:, a] - pos[:, k])
        q_hip = _rotation_between(ankle_new - pos[:, h], target - pos[:, h])
        glob[:, h] = rot.quat_mul(q_hip, glob[:, h])
        glob[:, k] = rot.quat_mul(q_hip, rot.quat_mul(q_knee, glob[:, k]))
        if foot_rotations is not None:
            extra = rot.quat_mul(foot_rotations[:, side], rot.quat_conjugate(glob[:, a]))
            line = target - pos[:, h]
            line /= np.linalg.norm(line, axis=-1, keepdims=True)
            # the vertical part of the foot's extra turn, about the hip-target line
            twist = rot.quat_to_axis_angle(extra)[:, 2:3] * line[:, 2:3] * line
            q_twist = rot.quat_from_axis_angle(twist)
            glob[:, h] = rot.quat_mul(q_twist, glob[:, h])
            glob[:, k] = rot.quat_mul(q_twist, glob[:, k])
            toe = cv.BODY_INDEX[ankle_n.replace("Ankle", "Toe")]
            glob[:, toe] = rot.quat_mul(extra, glob[:, toe])
            glob[:, a] = foot_rotations[:, side]
        # otherwise glob[:, a] (the foot) keeps its animated world orientation
    return global_to_local(glob)
