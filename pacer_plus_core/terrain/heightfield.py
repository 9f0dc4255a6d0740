"""Terrain as a regular height grid: generators, a vectorised height query, MuJoCo height fields.

The grid covers ``[origin, origin + (ncol - 1, nrow - 1) * cell]`` in world xy (m); heights are
non-negative metres (MuJoCo height fields store 0..1 elevations scaled by a maximum). Generators
follow the PACER+ terrain families at pedestrian scale (smooth/rough slopes, stairs, discrete
obstacles; ``shared/reference/anchor-facts.md`` §5) plus the driving-scene pieces: a road with a
curb up to a sidewalk, a ramp at a crossing, a gutter.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class TerrainKind(enum.StrEnum):
    """Terrain families."""

    FLAT = "flat"
    SMOOTH_SLOPE = "smooth_slope"
    ROUGH_SLOPE = "rough_slope"
    STAIRS_UP = "stairs_up"
    STAIRS_DOWN = "stairs_down"
    OBSTACLES = "obstacles"
    CURB = "curb"  # road, 10-20 cm curb, sidewalk
    RAMP = "ramp"  # sidewalk ramping down to road level at a crossing
    GUTTER = "gutter"
    MIXED = "mixed"  # tiles of all of the above


@dataclass(frozen=True)
class Terrain:
    """A height grid.

    Attributes:
        heights: ``(nrow, ncol)`` metres, row = y index, column = x index, all >= 0.
        cell: grid spacing (m).
        origin: world xy of ``heights[0, 0]``.
        walkable: ``(nrow, ncol)`` bool, where pedestrians may be placed.
        kind: the family it was made as.
    """

    heights: np.ndarray
    cell: float
    origin: tuple[float, float]
    walkable: np.ndarray
    kind: TerrainKind = TerrainKind.FLAT

    @property
    def size(self) -> tuple[float, float]:
        """Extent in x and y (m)."""
        return ((self.heights.shape[1] - 1) * self.cell, (self.heights.shape[0] - 1) * self.cell)

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear ground height at world points ``(..., 2)``; clamped at the border."""
        xy = np.asarray(xy, dtype=np.float64)
        gx = np.clip((xy[..., 0] - self.origin[0]) / self.cell, 0.0, self.heights.shape[1] - 1.000001)
        gy = np.clip((xy[..., 1] - self.origin[1]) / self.cell, 0.0, self.heights.shape[0] - 1.000001)
        ix, iy = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
        fx, fy = gx - ix, gy - iy
        h = self.heights
        top = h[iy, ix] * (1 - fx) + h[iy, ix + 1] * fx
        bottom = h[iy + 1, ix] * (1 - fx) + h[iy + 1, ix + 1] * fx
        return top * (1 - fy) + bottom * fy

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Same as ``height_at``: a terrain is a height function."""
        return self.height_at(xy)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether world points ``(..., 2)`` lie on the height field, ``margin`` m inside its border.

        Beyond the border the simulation has no ground (``height_at`` only clamps).
        """
        xy = np.asarray(xy, dtype=np.float64)
        lo = np.asarray(self.origin) + margin
        hi = np.asarray(self.origin) + np.asarray(self.size) - margin
        return np.all((xy >= lo) & (xy <= hi), axis=-1)

    def sample_walkable(self, rng: np.random.Generator, n: int, margin: float = 3.0) -> np.ndarray:
        """``(n, 2)`` random walkable world points at least ``margin`` m from the border."""
        rows, cols = np.nonzero(self.walkable)
        x = self.origin[0] + cols * self.cell
        y = self.origin[1] + rows * self.cell
        lo_x, hi_x = self.origin[0] + margin, self.origin[0] + self.size[0] - margin
        lo_y, hi_y = self.origin[1] + margin, self.origin[1] + self.size[1] - margin
        ok = (x > lo_x) & (x < hi_x) & (y > lo_y) & (y < hi_y)
        if not ok.any():
            raise ValueError("terrain has no walkable cell away from the border")
        pick = rng.choice(np.flatnonzero(ok), size=n)
        return np.stack([x[pick], y[pick]], axis=1) + rng.uniform(-0.5, 0.5, size=(n, 2)) * self.cell


def _grid(size: float, cell: float) -> tuple[np.ndarray, np.ndarray]:
    n = round(size / cell) + 1
    c = np.arange(n) * cell
    return np.meshgrid(c, c)  # x varies along columns, y along rows


def _tile(kind: TerrainKind, x: np.ndarray, y: np.ndarray, rng: np.random.Generator, difficulty: float):
    """Heights and walkable mask of one tile; x, y start at 0."""
    size = x.max()
    h = np.zeros_like(x)
    walk = np.ones_like(x, dtype=bool)
    if kind is TerrainKind.SMOOTH_SLOPE or kind is TerrainKind.ROUGH_SLOPE:
        grade = 0.05 + 0.10 * difficulty  # 5-15 % grades
        h = grade * np.minimum(x, size - x)  # up then down
        if kind is TerrainKind.ROUGH_SLOPE:
            h = h + rng.uniform(0.0, 0.02 + 0.03 * difficulty, size=x.shape)
    elif kind in (TerrainKind.STAIRS_UP, TerrainKind.STAIRS_DOWN):
        rise, run = 0.10 + 0.08 * difficulty, 0.32
        steps = np.floor(np.minimum(x, size - x) / run)
        h = np.minimum(steps, 6) * rise
        if kind is TerrainKind.STAIRS_DOWN:
            h = h.max() - h
    elif kind is TerrainKind.OBSTACLES:
        for _ in range(int(6 + 10 * difficulty)):
            cx, cy = rng.uniform(1, size - 1, size=2)
            w, d = rng.uniform(0.3, 1.0, size=2)
            box = (np.abs(x - cx) < w / 2) & (np.abs(y - cy) < d / 2)
            h = np.where(box, rng.uniform(0.03, 0.06 + 0.10 * difficulty), h)
    elif kind is TerrainKind.CURB:
        curb = rng.uniform(0.10, 0.20)
        h = np.where(y > 0.5 * size, curb, 0.0)  # road (y < half) and sidewalk
    elif kind is TerrainKind.RAMP:
        curb = rng.uniform(0.10, 0.20)
        ramp = np.clip((y - 0.4 * size) / (0.2 * size), 0.0, 1.0)
        h = np.where(np.abs(x - 0.5 * size) < 1.0, curb * ramp, np.where(y > 0.5 * size, curb, 0.0))
    elif kind is TerrainKind.GUTTER:
        h = np.full_like(x, 0.08)
        h = np.where(np.abs(y - 0.5 * size) < 0.25, 0.08 - 0.06 * (1 - np.abs(y - 0.5 * size) / 0.25), h)
    return h, walk


def make_terrain(
    kind: TerrainKind | str = TerrainKind.FLAT,
    seed: int = 0,
    size: float = 20.0,
    cell: float = 0.1,
    difficulty: float = 0.5,
    tiles: int = 3,
) -> Terrain:
    """Build a terrain from a seed.

    Args:
        kind: a family, or ``mixed`` for ``tiles`` x ``tiles`` tiles of random families.
        seed: random seed (same seed, same terrain).
        size: side of one tile (m).
        cell: grid spacing (m).
        difficulty: 0-1, scales grades, step rises and obstacle heights.
        tiles: tiles per side for ``mixed``.
    """
    kind = TerrainKind(kind)
    rng = np.random.default_rng(seed)
    x, y = _grid(size, cell)
    if kind is not TerrainKind.MIXED:
        h, walk = _tile(kind, x, y, rng, difficulty)
        return Terrain(h - h.min(), cell, (-size / 2, -size / 2), walk, kind)
    families = [k for k in TerrainKind if k not in (TerrainKind.MIXED,)]
    n = x.shape[0]
    full = np.zeros((n * tiles - (tiles - 1), n * tiles - (tiles - 1)))
    walk = np.ones_like(full, dtype=bool)
    for r in range(tiles):
        for c in range(tiles):
            fam = families[rng.integers(len(families))] if (r, c) != (tiles // 2, tiles // 2) else TerrainKind.FLAT
            h, w = _tile(fam, x, y, rng, difficulty)
            sl = (slice(r * (n - 1), r * (n - 1) + n), slice(c * (n - 1), c * (n - 1) + n))
            full[sl] = np.maximum(full[sl], h)
            walk[sl] &= w
    extent = (n - 1) * cell * tiles
    return Terrain(full - full.min(), cell, (-extent / 2, -extent / 2), walk, kind)


def hfield_arrays(terrain: Terrain) -> tuple[np.ndarray, float]:
    """MuJoCo height-field data (row-major, 0..1) and its elevation scale (m)."""
    top = max(float(terrain.heights.max()), 1e-3)
    return (terrain.heights / top).astype(np.float64), top
