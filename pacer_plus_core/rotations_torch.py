"""Rotation math for torch tensors: the batched twin of ``pacer_plus_core.rotations``.

Same names, conventions and semantics (w-first ``(..., 4)`` unit quaternions, z-up), so code can
move between numpy and torch without re-deriving formulas. Only what batched observation, reward
and policy code needs lives here; tests check each function against the numpy version and scipy.
"""

from __future__ import annotations

import torch

_EPS = 1e-9


def quat_normalize(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternions ``(..., 4)``; zero-norm inputs become the identity."""
    n = q.norm(dim=-1, keepdim=True)
    ident = torch.zeros_like(q)
    ident[..., 0] = 1.0
    return torch.where(n > _EPS, q / n.clamp_min(_EPS), ident)


def quat_conjugate(q: torch.Tensor) -> torch.Tensor:
    """Conjugate (= inverse for unit quaternions), ``(..., 4)`` w-first."""
    return torch.cat([q[..., :1], -q[..., 1:]], dim=-1)


quat_inverse = quat_conjugate


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product ``a * b`` (apply b first, then a), ``(..., 4)`` w-first."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        dim=-1,
    )


def quat_apply(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors ``v (..., 3)`` by unit quaternions ``q (..., 4)`` (broadcasting)."""
    lead = torch.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    q = q.expand(*lead, 4)
    v = v.expand(*lead, 3)
    u = q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v, dim=-1)
    return v + q[..., :1] * t + torch.linalg.cross(u, t, dim=-1)


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)``."""
    w, x, y, z = quat_normalize(q).unbind(-1)
    return torch.stack(
        [
            torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            torch.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            torch.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        dim=-2,
    )


def quat_to_sixd(q: torch.Tensor) -> torch.Tensor:
    """6-D rotation ``(..., 6)``: first two rotation-matrix columns."""
    m = quat_to_matrix(q)
    return torch.cat([m[..., :, 0], m[..., :, 1]], dim=-1)


def quat_from_axis_angle(aa: torch.Tensor) -> torch.Tensor:
    """Quaternions ``(..., 4)`` from rotation vectors ``(..., 3)``."""
    angle = aa.norm(dim=-1, keepdim=True)
    half = 0.5 * angle
    scale = torch.where(angle > 1e-6, torch.sin(half) / angle.clamp_min(_EPS), 0.5 - angle**2 / 48.0)
    return torch.cat([torch.cos(half), aa * scale], dim=-1)


def quat_to_axis_angle(q: torch.Tensor) -> torch.Tensor:
    """Rotation vectors ``(..., 3)``, angle in [0, pi]."""
    q = quat_normalize(q)
    q = torch.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = v.norm(dim=-1, keepdim=True)
    angle = 2.0 * torch.atan2(s, q[..., :1])
    scale = torch.where(s > 1e-6, angle / s.clamp_min(_EPS), 2.0 / q[..., :1].clamp_min(_EPS))
    return v * scale


def heading_angle(q: torch.Tensor) -> torch.Tensor:
    """Yaw (radians) of the frame's ground-projected x axis, ``(...,)``."""
    w, x, y, z = q.unbind(-1)
    # x axis of R(q) is the first matrix column; only its x and y components are needed.
    fx = 1 - 2 * (y * y + z * z)
    fy = 2 * (x * y + w * z)
    return torch.atan2(fy, fx)


def quat_from_heading(yaw: torch.Tensor) -> torch.Tensor:
    """Pure-yaw quaternions ``(..., 4)``."""
    zeros = torch.zeros_like(yaw)
    return torch.stack([torch.cos(0.5 * yaw), zeros, zeros, torch.sin(0.5 * yaw)], dim=-1)


def heading_quat_inv(q: torch.Tensor) -> torch.Tensor:
    """Inverse heading rotation: world vectors into the root's heading frame."""
    return quat_from_heading(-heading_angle(q))


def to_heading_frame(root_quat: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Express world vectors ``v (..., 3)`` in the heading frame of ``root_quat``."""
    return quat_apply(heading_quat_inv(root_quat), v)
