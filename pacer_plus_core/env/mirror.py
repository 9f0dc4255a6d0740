"""Left/right mirror of observations and actions, for the symmetry loss (``ppo.sym_coef``).

The body is mirror-symmetric about its sagittal plane (``humanoid.body``), so mirroring a state
through the heading frame's x-z plane (y → −y) and swapping left and right gives a state the
policy should answer with the mirrored action. Every block of the observation (``env/layout.py``)
mirrors as a signed permutation of its values:

- positions, velocities and the trajectory's xy: sides swap, y negates;
- angular velocities (pseudo-vectors, ``ω' = det(S) S ω``): sides swap, x and z negate;
- 6-D rotations (first two columns of ``R``; ``R' = S R S`` gives ``c0' = S c0``, ``c1' = −S c1``):
  sides swap, signs ``(+, −, +, −, +, −)``; the goal's rotation differences minus identity's 6-D
  mirror the same way, since the map keeps the identity;
- the height map's lateral axis (a symmetric grid) reverses; the mask's sides swap;
- the reference preview: y of each position and the heading's sine negate, the ankles swap.

Actions are hinge angles (x, y, z per joint): sides swap, rotations about x and z negate and about
y stay (``humanoid.body.joint_ranges``, ``motion.clip.mirror``). PACER+ trains with the same kind of
symmetry loss (``shared/reference/anchor-facts.md`` §3.1: ``motion_sym_loss``).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.layout import HEIGHT_MAP_SIZE, observation_layout, observation_size

_POS = np.array([1.0, -1.0, 1.0])
_ANGVEL = np.array([-1.0, 1.0, -1.0])
_SIXD = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
_HINGE = np.array([-1.0, 1.0, -1.0])

_BODY_RULES = {"body_rot": _SIXD, "body_vel": _POS, "body_angvel": _ANGVEL, "goal_dpos": _POS,
               "goal_drot": _SIXD, "goal_dvel": _POS, "goal_dangvel": _ANGVEL, "goal_pos": _POS,
               "goal_rot": _SIXD, "prior_dpos": _POS, "prior_drot": _SIXD}  # fmt: skip


def _per_body(start: int, bodies: np.ndarray, signs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices and signs of a ``(len(bodies), len(signs))`` block whose rows come from ``bodies``."""
    width = len(signs)
    idx = start + (bodies[:, None] * width + np.arange(width)[None, :])
    return idx.reshape(-1), np.tile(signs, len(bodies))


# a preview row (layout.PREVIEW_WIDTH): pelvis xyz, heading cos/sin, left ankle xyz, right ankle xyz
_PREVIEW_PERM = np.array([0, 1, 2, 3, 4, 8, 9, 10, 5, 6, 7])
_PREVIEW_SIGN = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0, 1.0])


@cache
def observation_mirror(with_prior: bool = True, preview: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(perm, sign)`` with ``mirrored = obs[..., perm] * sign`` (an involution)."""
    swap = np.array(cv.MIRROR_BODIES)
    perm = np.arange(observation_size(with_prior, preview))
    sign = np.ones(observation_size(with_prior, preview))
    for name, block in observation_layout(with_prior, preview).items():
        sl = block.slice
        if name == "body_pos":  # bodies 1..23, the root dropped
            idx, sg = _per_body(block.start, swap[1:] - 1, _POS)
        elif name in _BODY_RULES:
            idx, sg = _per_body(block.start, swap, _BODY_RULES[name])
        elif name == "traj":
            idx, sg = _per_body(block.start, np.arange(block.shape[0]), np.array([1.0, -1.0]))
        elif name == "height_map":  # row-major (forward x, lateral y); the lateral grid is symmetric
            grid = np.arange(block.size).reshape(HEIGHT_MAP_SIZE, HEIGHT_MAP_SIZE)[:, ::-1]
            idx, sg = block.start + grid.reshape(-1), np.ones(block.size)
        elif name == "mask":
            idx, sg = block.start + swap, np.ones(block.size)
        elif name == "preview":
            rows = block.start + block.shape[1] * np.arange(block.shape[0])[:, None]
            idx, sg = (rows + _PREVIEW_PERM).reshape(-1), np.tile(_PREVIEW_SIGN, block.shape[0])
        elif name == "root_height":
            continue
        else:
            raise KeyError(f"no mirror rule for observation block {name!r}")
        perm[sl], sign[sl] = idx, sg
    return perm, sign


@cache
def action_mirror() -> tuple[np.ndarray, np.ndarray]:
    """``(perm, sign)`` of the 69 hinge actions: ``mirrored = act[..., perm] * sign``."""
    joints = np.array(cv.MIRROR_BODIES[1:]) - 1
    idx, sign = _per_body(0, joints, _HINGE)
    return idx, sign


def mirror_observations(obs, with_prior: bool = True, preview: int = 0):
    """Mirror a batch of observations ``(..., D)`` (numpy or torch)."""
    perm, sign = observation_mirror(with_prior, preview)
    return _apply(obs, perm, sign)


def mirror_actions(act):
    """Mirror a batch of actions ``(..., 69)`` (numpy or torch)."""
    perm, sign = action_mirror()
    return _apply(act, perm, sign)


def mirrored(fn, obs, with_prior: bool = True, preview: int = 0):
    """``M fn(M obs)``: the actions ``fn`` gives the mirrored states, mirrored back (numpy or torch)."""
    return mirror_actions(fn(mirror_observations(obs, with_prior, preview)))


def _apply(x, perm: np.ndarray, sign: np.ndarray):
    if isinstance(x, np.ndarray):
        return x[..., perm] * sign.astype(x.dtype)
    import torch

    return x[..., torch.from_numpy(perm)] * torch.from_numpy(sign).to(x.dtype)
