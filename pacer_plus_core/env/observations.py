"""PACER+ observations, batched in numpy (layout in ``env/layout.py``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.layout import PREVIEW_BODIES, height_map_points, observation_layout, observation_size
from pacer_plus_core.terrain import Terrain

_IDENTITY_6D = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
HEIGHT_MAP_CLIP = 1.0  # m; PACER+ clips at 3 m, pedestrians never see more than a metre
_PREVIEW_IDS = [cv.BODY_INDEX[b] for b in PREVIEW_BODIES]


@dataclass(frozen=True)
class BodyState:
    """World state of the 24 bodies of N pedestrians.

    Attributes:
        pos: ``(N, 24, 3)`` joint positions.
        rot: ``(N, 24, 4)`` world rotations, w-first.
        vel: ``(N, 24, 3)`` linear velocities.
        angvel: ``(N, 24, 3)`` angular velocities (world frame).
    """

    pos: np.ndarray
    rot: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray


def previous_poses(pos: np.ndarray, quat: np.ndarray, vel: np.ndarray, angvel: np.ndarray,
                   dt: float = cv.CONTROL_DT) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Poses one step of ``dt`` back whose finite differences to ``pos, quat`` are ``vel``, ``angvel``.

    The inverse of the finite-difference velocities (world frame, ``rotations.angular_velocity``)
    both the environment and the runtime observe: training resets and the runtime's activation and
    recovery start from the reference's velocities this way.
    """
    return pos - vel * dt, rot.quat_mul(rot.quat_from_axis_angle(-angvel * dt), quat)


def rotation_difference(ref: np.ndarray, sim: np.ndarray) -> np.ndarray:
    """``ref ⊗ sim⁻¹`` (the world rotation taking sim to ref), ``(..., 4)``."""
    return rot.quat_mul(ref, rot.quat_conjugate(sim))


def _to_heading(c: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate world vectors ``(N, ..., 3)`` by -yaw (``c, s``: cos/sin of yaw, ``(N,)``)."""
    shape = (-1,) + (1,) * (v.ndim - 2)
    c, s = c.reshape(shape), s.reshape(shape)
    out = np.empty_like(v)
    out[..., 0] = c * v[..., 0] + s * v[..., 1]
    out[..., 1] = -s * v[..., 0] + c * v[..., 1]
    out[..., 2] = v[..., 2]
    return out


def _sixd_heading(c: np.ndarray, s: np.ndarray, mats: np.ndarray) -> np.ndarray:
    """6-D of ``R_h⁻¹ · M`` for matrices ``(N, 24, 3, 3)``."""
    cols = np.concatenate([mats[..., :, 0], mats[..., :, 1]], axis=-1).reshape(*mats.shape[:-2], 2, 3)
    return _to_heading(c, s, cols).reshape(*mats.shape[:-2], 6)


def _drot_sixd(inv: np.ndarray, ref_q: np.ndarray, sim_q: np.ndarray) -> np.ndarray:
    """6-D of the heading-frame rotation difference ``q_h⁻¹ (ref ⊗ sim⁻¹) q_h``, minus identity's."""
    d = rot.quat_mul(rot.quat_mul(inv, rotation_difference(ref_q, sim_q)), rot.quat_conjugate(inv))
    m = rot.quat_to_matrix(d)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], axis=-1) - _IDENTITY_6D


def compute_observations(
    sim: BodyState,
    ref: BodyState,
    mask: np.ndarray,
    traj_future: np.ndarray,
    terrain: Terrain,
    prior: BodyState | None = None,
    preview: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """The observation vectors ``(N, D)`` float32.

    Args:
        sim: simulated bodies.
        ref: reference bodies (the masked motion goal's source).
        mask: ``(N, 24)`` bool, bodies to track.
        traj_future: ``(N, 10, 2)`` world xy of the future root targets.
        terrain: the ground.
        prior: the planner's full-body reference (None: paper layout without the prior block).
        preview: the reference ahead, ``(pos (N, K, 24, 3), rot (N, K, 24, 4))`` world body
            positions and rotations at the K previewed frames (None: no preview block).
    """
    n = sim.pos.shape[0]
    k = 0 if preview is None else preview[0].shape[1]
    layout = observation_layout(prior is not None, k)
    out = np.empty((n, observation_size(prior is not None, k)), dtype=np.float32)
    root = sim.pos[:, 0]
    yaw = rot.heading_angle(sim.rot[:, 0])
    c, s = np.cos(yaw), np.sin(yaw)

    def put(name: str, value: np.ndarray) -> None:
        out[:, layout[name].slice] = value.reshape(n, -1)

    sim_m = rot.quat_to_matrix(sim.rot)
    ref_m = rot.quat_to_matrix(ref.rot)
    sim_pos_h = _to_heading(c, s, sim.pos - root[:, None])
    sim_rot_h = _sixd_heading(c, s, sim_m)
    put("body_pos", sim_pos_h[:, 1:])
    put("root_height", root[:, 2] - terrain.height_at(root[:, :2]))
    put("body_rot", sim_rot_h)
    put("body_vel", _to_heading(c, s, sim.vel))
    put("body_angvel", _to_heading(c, s, sim.angvel))

    d = traj_future - root[:, None, :2]
    put("traj", np.stack([c[:, None] * d[..., 0] + s[:, None] * d[..., 1],
                          -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]], axis=-1))  # fmt: skip

    pts = height_map_points()
    wx = root[:, None, 0] + c[:, None] * pts[:, 0] - s[:, None] * pts[:, 1]
    wy = root[:, None, 1] + s[:, None] * pts[:, 0] + c[:, None] * pts[:, 1]
    ground = terrain.height_at(root[:, :2])
    heights = terrain.height_at(np.stack([wx, wy], axis=-1)) - ground[:, None]
    put("height_map", np.clip(heights, -HEIGHT_MAP_CLIP, HEIGHT_MAP_CLIP))

    m = mask[..., None].astype(np.float64)
    inv = rot.quat_from_heading(-yaw)[:, None]
    dpos = _to_heading(c, s, ref.pos - sim.pos)
    drot = _drot_sixd(inv, ref.rot, sim.rot)
    put("goal_dpos", m * dpos)
    put("goal_drot", m * drot)
    put("goal_dvel", m * _to_heading(c, s, ref.vel - sim.vel))
    put("goal_dangvel", m * _to_heading(c, s, ref.angvel - sim.angvel))
    put("goal_pos", np.where(m > 0, _to_heading(c, s, ref.pos - root[:, None]), sim_pos_h))
    put("goal_rot", np.where(m > 0, _sixd_heading(c, s, ref_m), sim_rot_h))
    put("mask", mask.astype(np.float32))
    if prior is not None:
        same = prior is ref  # the CPU configuration's prior is the planner reference itself
        put("prior_dpos", dpos if same else _to_heading(c, s, prior.pos - sim.pos))
        put("prior_drot", drot if same else _drot_sixd(inv, prior.rot, sim.rot))
    if k:
        put("preview", preview_features(root, yaw, *preview))
    return out


def preview_features(root: np.ndarray, yaw: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """``(N, K, 11)``: the previewed reference pelvis and ankles relative to the simulated root.

    Args:
        root: ``(N, 3)`` simulated root position; ``yaw`` ``(N,)`` its heading.
        pos, quat: ``(N, K, 24, 3)`` / ``(N, K, 24, 4)`` reference bodies at the previewed frames.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    rel = _to_heading(c, s, pos[:, :, _PREVIEW_IDS] - root[:, None, None])  # (N, K, 3, 3)
    dyaw = rot.heading_angle(quat[:, :, 0]) - yaw[:, None]
    return np.concatenate([rel[:, :, 0], np.cos(dyaw)[..., None], np.sin(dyaw)[..., None],
                           rel[:, :, 1], rel[:, :, 2]], axis=-1)  # fmt: skip
