"""The observation layout, declared once: names, shapes and slices of every block.

All vectors are in the heading frame of the simulated root (yaw removed, z up), so the
observation does not change when the whole world is rotated about z or translated.

| block | shape | content |
|---|---|---|
| ``body_pos`` | 23 × 3 | body positions relative to the root (root itself dropped) |
| ``root_height`` | 1 | root height above the terrain under it |
| ``body_rot`` | 24 × 6 | body rotations, 6-D (first two matrix columns) |
| ``body_vel`` | 24 × 3 | body linear velocities |
| ``body_angvel`` | 24 × 3 | body angular velocities |
| ``traj`` | 10 × 2 | future root targets at 0.5 s spacing, relative to the root |
| ``height_map`` | 20 × 20 | terrain height minus the ground under the root, 2 m ahead × 2 m wide |
| ``goal_dpos`` | 24 × 3 | masked: reference − simulated body position (0 where unmasked) |
| ``goal_drot`` | 24 × 6 | masked: 6-D of (reference ⊗ simulated⁻¹) minus identity's 6-D |
| ``goal_dvel`` | 24 × 3 | masked: velocity difference |
| ``goal_dangvel`` | 24 × 3 | masked: angular-velocity difference |
| ``goal_pos`` | 24 × 3 | reference body position relative to the root (simulated where unmasked) |
| ``goal_rot`` | 24 × 6 | reference body rotation 6-D (simulated where unmasked) |
| ``mask`` | 24 | 1 for tracked bodies |
| ``prior_dpos`` | 24 × 3 | planner reference − simulated body position (all bodies) |
| ``prior_drot`` | 24 × 6 | planner reference rotation difference, 6-D minus identity |
| ``preview`` | K × 11 | optional: reference K frames ahead: pelvis xyz, heading cos/sin, ankles xyz |

The first five blocks are the paper's proprioception, ``traj`` and ``height_map`` its trajectory
goal, ``goal_*`` and ``mask`` its masked motion goal; ``prior_*`` is our planner prior;
``preview`` (off unless a policy was trained with it) shows where the reference pelvis and feet
will be, so that a step into a turn or a stop can be prepared before the reference takes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from pacer_plus_core import conventions as cv

NUM_TRAJ_POINTS = 10
TRAJ_SPACING_S = 0.5
HEIGHT_MAP_SIZE = 20
HEIGHT_MAP_EXTENT = ((0.0, 2.0), (-1.0, 1.0))  # forward x, lateral y (m), PACER+'s square fov
PREVIEW_BODIES = ("Pelvis", "L_Ankle", "R_Ankle")
PREVIEW_WIDTH = 11  # pelvis xyz, pelvis heading cos/sin, left ankle xyz, right ankle xyz


@dataclass(frozen=True)
class Block:
    """One named slice of the observation vector."""

    name: str
    shape: tuple[int, ...]
    start: int

    @property
    def size(self) -> int:
        """Number of floats."""
        return int(np.prod(self.shape))

    @property
    def slice(self) -> slice:
        """Where it sits in the observation vector."""
        return slice(self.start, self.start + self.size)


def _blocks(with_prior: bool, preview: int) -> tuple[Block, ...]:
    b = cv.NUM_BODIES
    specs = [
        ("body_pos", (b - 1, 3)), ("root_height", (1,)), ("body_rot", (b, 6)), ("body_vel", (b, 3)),
        ("body_angvel", (b, 3)), ("traj", (NUM_TRAJ_POINTS, 2)), ("height_map", (HEIGHT_MAP_SIZE, HEIGHT_MAP_SIZE)),
        ("goal_dpos", (b, 3)), ("goal_drot", (b, 6)), ("goal_dvel", (b, 3)), ("goal_dangvel", (b, 3)),
        ("goal_pos", (b, 3)), ("goal_rot", (b, 6)), ("mask", (b,)),
    ]  # fmt: skip
    if with_prior:
        specs += [("prior_dpos", (b, 3)), ("prior_drot", (b, 6))]
    if preview:
        specs += [("preview", (preview, PREVIEW_WIDTH))]
    out, start = [], 0
    for name, shape in specs:
        out.append(Block(name, shape, start))
        start += out[-1].size
    return tuple(out)


@cache
def observation_layout(with_prior: bool = True, preview: int = 0) -> dict[str, Block]:
    """Blocks by name, in order (the paper configuration has no prior; ``preview``: frames previewed)."""
    return {b.name: b for b in _blocks(with_prior, preview)}


def observation_size(with_prior: bool = True, preview: int = 0) -> int:
    """Length of the observation vector: 1,378 without the prior, 1,594 with it, + 11 per preview frame."""
    blocks = list(observation_layout(with_prior, preview).values())
    return blocks[-1].start + blocks[-1].size


def height_map_points() -> np.ndarray:
    """``(400, 2)`` sample points in the heading frame (x forward, y left), row-major."""
    (x0, x1), (y0, y1) = HEIGHT_MAP_EXTENT
    xs = np.linspace(x0, x1, HEIGHT_MAP_SIZE)
    ys = np.linspace(y0, y1, HEIGHT_MAP_SIZE)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([gx.reshape(-1), gy.reshape(-1)], axis=1)
