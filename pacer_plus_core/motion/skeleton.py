"""The kinematic skeleton motion is expressed on, and forward kinematics over it.

A ``Skeleton`` is the 24 parent-relative joint offsets of a body plus points on its soles; motion
clips store rotations only (and a root path), so one clip plays on any body size.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import numba
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core import rotations_jit as rj
from pacer_plus_core.humanoid.body import BodyParams, BodySpec, design_body


@dataclass(frozen=True)
class Skeleton:
    """Offsets and sole points of a body.

    Attributes:
        offsets: ``(24, 3)`` joint positions relative to the parent joint in the rest pose (m);
            row 0 (the root) is zero.
        sole_bodies: ``(K,)`` body index of each sole point.
        sole_local: ``(K, 3)`` sole points in their body's frame (m).
        sole_foot: ``(K,)`` 0 for the left foot, 1 for the right.
        pelvis_height: pelvis height above the soles in the rest pose (m).
    """

    offsets: np.ndarray
    sole_bodies: np.ndarray
    sole_local: np.ndarray
    sole_foot: np.ndarray
    pelvis_height: float

    @staticmethod
    def from_body(spec: BodySpec) -> Skeleton:
        """Skeleton of a designed body: foot-box bottom corners and the toe-box front corners."""
        offsets = np.array([link.offset for link in spec.links], dtype=np.float64)
        offsets[0] = 0.0
        bodies, points, feet = [], [], []
        for foot, side in enumerate("LR"):
            for part in ("Ankle", "Toe"):
                link = spec.link(f"{side}_{part}")
                c, h = np.array(link.geom.pos), np.array(link.geom.size)
                xs = (-1, 1) if part == "Ankle" else (1,)
                for sx, sy in itertools.product(xs, (-1, 1)):
                    bodies.append(cv.BODY_INDEX[link.name])
                    points.append(c + np.array([sx * h[0], sy * h[1], -h[2]]))
                    feet.append(foot)
        return Skeleton(offsets, np.array(bodies), np.array(points), np.array(feet), spec.pelvis_height)


@cache
def default_skeleton() -> Skeleton:
    """The skeleton of the default body (1.72 m, 68 kg, male): the library's reference."""
    return Skeleton.from_body(design_body(BodyParams()))


LEG_BODIES = 9
"""The pelvis and both legs are bodies 0-8 (``cv.BODY_NAMES`` is depth first): ``forward_kinematics(...,
bodies=LEG_BODIES)`` computes only them, for code that needs only the feet."""


def forward_kinematics(
    local_rot: np.ndarray, root_pos: np.ndarray, skeleton: Skeleton | None = None, bodies: int = cv.NUM_BODIES
) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions and rotations.

    Args:
        local_rot: ``(T, 24, 4)`` w-first; row 0 is the root's world rotation, the others are
            relative to the parent body.
        root_pos: ``(T, 3)`` world position of the pelvis joint (m).
        skeleton: the body; ``default_skeleton()`` when None.
        bodies: only the first ``bodies`` bodies (every body's parent comes before it; ``LEG_BODIES``:
            the pelvis and the legs, a third of the work).

    Returns:
        ``(positions (T, bodies, 3), rotations (T, bodies, 4))`` in the world frame.
    """
    skel = skeleton or default_skeleton()
    local = np.ascontiguousarray(local_rot, dtype=np.float64)
    lead = local.shape[:-2]
    root = np.ascontiguousarray(np.broadcast_to(root_pos, (*lead, 3)), dtype=np.float64)
    pos = np.empty((*lead, bodies, 3))
    grot = np.empty((*lead, bodies, 4))
    _fk_kernel(local.reshape(-1, local.shape[-2], 4), root.reshape(-1, 3), skel.offsets, _PARENTS, bodies,
               pos.reshape(-1, bodies, 3), grot.reshape(-1, bodies, 4))  # fmt: skip
    return pos, grot


_PARENTS = np.array(cv.PARENTS, dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def _fk_kernel(local, root, offsets, parents, bodies, pos, grot) -> None:  # pragma: no cover - compiled
    """Forward kinematics of ``(M, 24, 4)`` rotations into ``pos`` / ``grot`` (the numpy formulas, per frame)."""
    for t in range(local.shape[0]):
        pos[t, 0] = root[t]
        grot[t, 0] = local[t, 0]
        for j in range(1, bodies):
            p = parents[j]
            g = rj.quat(grot[t], p)
            pos[t, j] = rj.add(rj.vec(pos[t], p), rj.quat_apply(g, rj.vec(offsets, j)))
            grot[t, j] = rj.quat_mul(g, rj.quat(local[t], j))


def global_to_local(global_rot: np.ndarray) -> np.ndarray:
    """Inverse of the rotation part of FK: ``(..., 24, 4)`` world rotations to parent-relative."""
    local = np.empty_like(global_rot)
    local[..., 0, :] = global_rot[..., 0, :]
    parents = list(cv.PARENTS[1:])
    local[..., 1:, :] = rot.quat_mul(rot.quat_conjugate(global_rot[..., parents, :]), global_rot[..., 1:, :])
    return local


def sole_positions(positions: np.ndarray, rotations: np.ndarray, skeleton: Skeleton | None = None) -> np.ndarray:
    """World positions ``(T, K, 3)`` of the sole points, from FK output."""
    skel = skeleton or default_skeleton()
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    out = np.empty((len(pos), len(skel.sole_bodies), 3))
    _soles_kernel(pos, np.ascontiguousarray(rotations, dtype=np.float64), skel.sole_bodies, skel.sole_local, out)
    return out


@numba.njit(cache=True, nogil=True)
def _soles_kernel(pos, grot, bodies, local, out):  # pragma: no cover - compiled
    for t in range(len(pos)):
        for k in range(len(bodies)):
            b = bodies[k]
            out[t, k] = rj.add(rj.vec(pos[t], b), rj.quat_apply(rj.quat(grot[t], b), rj.vec(local, k)))
