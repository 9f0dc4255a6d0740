"""Rotation math in numpy, in the project's conventions.

Quaternions are ``(..., 4)`` arrays, **w first** ``(w, x, y, z)``, unit norm, z-up world.
Every function broadcasts over leading dimensions, returns new arrays and never edits its inputs.
``pacer_plus_core.rotations_torch`` has the same functions for torch tensors (same names, same
semantics), for the environment's and trainer's batched code.

The 6-D rotation representation is the first two columns of the rotation matrix, concatenated
``(R[:, 0], R[:, 1])`` (Zhou et al. 2019); ``sixd_to_matrix`` recovers R by Gram-Schmidt.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.floating]

_EPS = 1e-9


def _as(x: ArrayLike) -> Array:
    arr = np.asarray(x)
    return arr if arr.dtype.kind == "f" else arr.astype(np.float64)  # (np.issubdtype costs ~3 µs a call)


def quat_identity(shape: tuple[int, ...] = ()) -> Array:
    """Identity quaternions of the given leading shape, ``shape + (4,)``."""
    q = np.zeros((*shape, 4))
    q[..., 0] = 1.0
    return q


def quat_normalize(q: ArrayLike) -> Array:
    """Unit quaternions ``(..., 4)``; zero-norm inputs become the identity."""
    q = _as(q)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    out = q / np.maximum(n, _EPS)
    return np.where(n > _EPS, out, quat_identity(q.shape[:-1]).astype(q.dtype))


def quat_conjugate(q: ArrayLike) -> Array:
    """Conjugate (= inverse for unit quaternions) of ``(..., 4)`` w-first quaternions."""
    q = _as(q)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


quat_inverse = quat_conjugate


def quat_mul(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product ``a * b`` (apply b first, then a), ``(..., 4)`` w-first."""
    a, b = _as(a), _as(b)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = aw * bw - ax * bx - ay * by - az * bz
    out[..., 1] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 2] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def quat_apply(q: ArrayLike, v: ArrayLike) -> Array:
    """Rotate vectors ``v (..., 3)`` by unit quaternions ``q (..., 4)``."""
    q, v = _as(q), _as(v)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    # t = 2 u x v; v' = v + w t + u x t (written out: np.cross is slow on small trailing axes)
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    out = np.empty((*np.broadcast_shapes(q.shape[:-1], v.shape[:-1]), 3), dtype=np.result_type(q, v))
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)
    return out


def quat_to_matrix(q: ArrayLike) -> Array:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions ``(..., 4)``."""
    q = quat_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty((*q.shape[:-1], 3, 3), dtype=q.dtype)
    m[..., 0, 0], m[..., 0, 1], m[..., 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    m[..., 1, 0], m[..., 1, 1], m[..., 1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    m[..., 2, 0], m[..., 2, 1], m[..., 2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(m: ArrayLike) -> Array:
    """Unit quaternions ``(..., 4)``, w >= 0, of rotation matrices ``(..., 3, 3)``.

    Uses the numerically stable branch (largest of w, x, y, z) per element.
    """
    m = _as(m)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    trace = m00 + m11 + m22
    cand = np.stack(
        [
            np.stack([1 + trace, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                      m[..., 1, 0] - m[..., 0, 1]], -1),
            np.stack([m[..., 2, 1] - m[..., 1, 2], 1 + m00 - m11 - m22,
                      m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]], -1),
            np.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0],
                      1 - m00 + m11 - m22, m[..., 1, 2] + m[..., 2, 1]], -1),
            np.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0],
                      m[..., 1, 2] + m[..., 2, 1], 1 - m00 - m11 + m22], -1),
        ],
        axis=-2,
    )  # fmt: skip
    choice = np.argmax(np.stack([trace, m00, m11, m22], -1), axis=-1)
    q = np.take_along_axis(cand, choice[..., None, None], axis=-2)[..., 0, :]
    q = quat_normalize(q)
    return np.where(q[..., :1] < 0, -q, q)


def quat_from_axis_angle(axis_angle: ArrayLike) -> Array:
    """Quaternions ``(..., 4)`` from rotation vectors ``(..., 3)`` (axis * angle, radians)."""
    aa = _as(axis_angle)
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(x/2)/x -> 1/2 as x -> 0; the series keeps small angles exact.
    scale = np.where(angle > 1e-6, np.sin(half) / np.maximum(angle, _EPS), 0.5 - angle**2 / 48.0)
    return np.concatenate([np.cos(half), aa * scale], axis=-1)


def quat_to_axis_angle(q: ArrayLike) -> Array:
    """Rotation vectors ``(..., 3)`` with angle in [0, pi] from quaternions ``(..., 4)``."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    scale = np.where(s > 1e-6, angle / np.maximum(s, _EPS), 2.0 / np.maximum(q[..., :1], _EPS))
    return v * scale


def quat_from_euler_xyz(angles: ArrayLike) -> Array:
    """Quaternion of intrinsic x-y-z hinge angles ``(..., 3)``: ``Rx(a) @ Ry(b) @ Rz(c)``.

    This is the rotation three MuJoCo hinges about x, y, z (in that order, in one body) produce.
    """
    a = _as(angles)
    zeros = np.zeros_like(a[..., :1])
    qx = quat_from_axis_angle(np.concatenate([a[..., :1], zeros, zeros], -1))
    qy = quat_from_axis_angle(np.concatenate([zeros, a[..., 1:2], zeros], -1))
    qz = quat_from_axis_angle(np.concatenate([zeros, zeros, a[..., 2:3]], -1))
    return quat_mul(quat_mul(qx, qy), qz)


def quat_to_euler_xyz(q: ArrayLike) -> Array:
    """Intrinsic x-y-z angles ``(..., 3)`` with ``Rx(a) Ry(b) Rz(c) = R(q)``; b in [-pi/2, pi/2].

    Near b = +-pi/2 (gimbal lock) a and c are not unique; c is set to 0 there.
    """
    m = quat_to_matrix(q)
    sb = np.clip(m[..., 0, 2], -1.0, 1.0)
    b = np.arcsin(sb)
    locked = np.abs(sb) > 1.0 - 1e-9
    a = np.where(locked, np.arctan2(m[..., 2, 1], m[..., 1, 1]), np.arctan2(-m[..., 1, 2], m[..., 2, 2]))
    c = np.where(locked, 0.0, np.arctan2(-m[..., 0, 1], m[..., 0, 0]))
    return np.stack([a, b, c], axis=-1)


def quat_to_sixd(q: ArrayLike) -> Array:
    """6-D rotation ``(..., 6)``: first two rotation-matrix columns (x and y axes of the frame)."""
    m = quat_to_matrix(q)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], axis=-1)


def sixd_to_matrix(d6: ArrayLike) -> Array:
    """Rotation matrices ``(..., 3, 3)`` from 6-D ``(..., 6)`` by Gram-Schmidt."""
    d6 = _as(d6)
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = a1 / np.maximum(np.linalg.norm(a1, axis=-1, keepdims=True), _EPS)
    a2p = a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1
    b2 = a2p / np.maximum(np.linalg.norm(a2p, axis=-1, keepdims=True), _EPS)
    b3 = np.cross(b1, b2)
    return np.stack([b1, b2, b3], axis=-1)


def sixd_to_quat(d6: ArrayLike) -> Array:
    """Quaternions ``(..., 4)`` from 6-D rotations ``(..., 6)``."""
    return matrix_to_quat(sixd_to_matrix(d6))


def heading_angle(q: ArrayLike) -> Array:
    """Yaw (radians, about +z) of the frame's x axis projected on the ground, ``(...,)``."""
    fwd = quat_apply(q, np.broadcast_to(np.array([1.0, 0.0, 0.0]), (*_as(q).shape[:-1], 3)))
    return np.arctan2(fwd[..., 1], fwd[..., 0])


def quat_from_heading(yaw: ArrayLike) -> Array:
    """Pure-yaw quaternions ``(..., 4)`` for heading angles ``(...,)``."""
    yaw = _as(yaw)[..., None]
    zeros = np.zeros_like(yaw)
    return np.concatenate([np.cos(0.5 * yaw), zeros, zeros, np.sin(0.5 * yaw)], axis=-1)


def heading_quat(q: ArrayLike) -> Array:
    """The yaw-only part of ``q`` (rotation about +z by ``heading_angle(q)``)."""
    return quat_from_heading(heading_angle(q))


def heading_quat_inv(q: ArrayLike) -> Array:
    """Inverse of ``heading_quat(q)``: takes world vectors into the root's heading frame."""
    return quat_from_heading(-heading_angle(q))


def to_heading_frame(root_quat: ArrayLike, v: ArrayLike) -> Array:
    """Express world vectors ``v (..., 3)`` in the heading frame of ``root_quat (..., 4)``.

    The heading frame is centred nowhere (apply it to differences), z-up, x along the root's
    ground-projected forward direction, so observations built with it do not depend on global yaw.
    ``root_quat`` broadcasts against ``v``'s leading dimensions.
    """
    return quat_apply(heading_quat_inv(root_quat), v)


def from_heading_frame(root_quat: ArrayLike, v: ArrayLike) -> Array:
    """Inverse of ``to_heading_frame``: heading-frame vectors back into the world frame."""
    return quat_apply(heading_quat(root_quat), v)


def quat_slerp(a: ArrayLike, b: ArrayLike, t: ArrayLike) -> Array:
    """Spherical interpolation from ``a`` (t=0) to ``b`` (t=1) along the short arc.

    Args:
        a, b: ``(..., 4)`` unit quaternions.
        t: interpolation weights broadcastable to ``(...,)``.
    """
    a, b = quat_normalize(a), quat_normalize(b)
    t = _as(t)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    small = sin_theta < 1e-6
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / np.where(small, 1.0, sin_theta))
    wb = np.where(small, t, np.sin(t * theta) / np.where(small, 1.0, sin_theta))
    return quat_normalize(wa * a + wb * b)


def quat_angle(a: ArrayLike, b: ArrayLike) -> Array:
    """Geodesic angle (radians, [0, pi]) between unit quaternions, ``(...,)``."""
    dot = np.abs(np.sum(quat_normalize(a) * quat_normalize(b), axis=-1))
    return 2.0 * np.arccos(np.clip(dot, -1.0, 1.0))


def angular_velocity(q0: ArrayLike, q1: ArrayLike, dt: float) -> Array:
    """World-frame angular velocity ``(..., 3)`` (rad/s) that turns ``q0`` into ``q1`` in ``dt``."""
    dq = quat_mul(q1, quat_conjugate(q0))
    return quat_to_axis_angle(dq) / dt


def xyzw_to_wxyz(q: ArrayLike) -> Array:
    """Reorder scipy/ROS ``(x, y, z, w)`` quaternions to ours ``(w, x, y, z)``."""
    q = _as(q)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def wxyz_to_xyzw(q: ArrayLike) -> Array:
    """Reorder our ``(w, x, y, z)`` quaternions to scipy/ROS ``(x, y, z, w)``."""
    q = _as(q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)
