"""The physics scene from a SUMO network: one height field in SUMO's frame (x east, y north).

Sidewalks, walking areas and everything off the roads (blocks) stand ``curb`` above the road;
car lanes, junction areas and crossings are at road level, so pedestrians step down a curb onto a
crossing and up again on the far side — as in a real town. Lanes are rasterised as their
centre-line segments thickened to the lane width, junctions as their polygons (``matplotlib``'s
point-in-polygon). A height field rather than meshes: MuJoCo collides meshes as convex hulls
(``shared/reference/sumo-coupling.md`` §5), and the runtime already uses height fields.
"""

from __future__ import annotations

import itertools

import numpy as np
from matplotlib.path import Path as MplPath

from pacer_plus_core.terrain import Terrain, TerrainKind

CURB_HEIGHT = 0.15
"""Sidewalk height above the road (m)."""


def _thick_segments(mask: np.ndarray, x0: float, y0: float, cell: float, shape: np.ndarray, width: float) -> None:
    """Set ``mask`` True within ``width / 2`` of the polyline ``shape``."""
    half = width / 2
    for p, q in itertools.pairwise(shape):
        lo = np.floor((np.minimum(p, q) - half - [x0, y0]) / cell).astype(int).clip(0)
        hi = np.ceil((np.maximum(p, q) + half - [x0, y0]) / cell).astype(int) + 1
        hi = np.minimum(hi, [mask.shape[1], mask.shape[0]])
        if np.any(hi <= lo):
            continue
        xs = x0 + cell * np.arange(lo[0], hi[0])
        ys = y0 + cell * np.arange(lo[1], hi[1])
        gx, gy = np.meshgrid(xs, ys)
        d = q - p
        t = np.clip(((gx - p[0]) * d[0] + (gy - p[1]) * d[1]) / max(float(d @ d), 1e-12), 0.0, 1.0)
        dist = np.hypot(gx - (p[0] + t * d[0]), gy - (p[1] + t * d[1]))
        mask[lo[1] : hi[1], lo[0] : hi[0]] |= dist <= half


def _polygon(mask: np.ndarray, x0: float, y0: float, cell: float, poly: np.ndarray) -> None:
    if len(poly) < 3:
        return
    lo = np.floor((poly.min(axis=0) - [x0, y0]) / cell).astype(int).clip(0)
    hi = np.minimum(np.ceil((poly.max(axis=0) - [x0, y0]) / cell).astype(int) + 1, [mask.shape[1], mask.shape[0]])
    if np.any(hi <= lo):
        return
    gx, gy = np.meshgrid(x0 + cell * np.arange(lo[0], hi[0]), y0 + cell * np.arange(lo[1], hi[1]))
    inside = MplPath(poly).contains_points(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    mask[lo[1] : hi[1], lo[0] : hi[0]] |= inside


def terrain_from_network(net, cell: float = 0.25, curb: float = CURB_HEIGHT, margin: float = 10.0) -> Terrain:
    """The height field of a ``sumolib`` network (read with internal edges); see the module docstring."""
    offset = np.array(net.getLocationOffset(), dtype=np.float64)
    (bx0, by0), (bx1, by1) = net.getBBoxXY()
    x0, y0 = bx0 - margin - offset[0], by0 - margin - offset[1]
    nx = int(np.ceil((bx1 - bx0 + 2 * margin) / cell)) + 1
    ny = int(np.ceil((by1 - by0 + 2 * margin) / cell)) + 1
    road, side, cross = (np.zeros((ny, nx), dtype=bool) for _ in range(3))
    for edge in net.getEdges(withInternal=True):
        func = edge.getFunction()
        for lane in edge.getLanes():
            shape = np.array(lane.getShape(), dtype=np.float64)[:, :2] - offset
            if func == "walkingarea":
                _polygon(side, x0, y0, cell, shape)
            elif func == "crossing":
                _thick_segments(cross, x0, y0, cell, shape, lane.getWidth())
            elif lane.allows("pedestrian") and not lane.allows("passenger"):
                _thick_segments(side, x0, y0, cell, shape, lane.getWidth())
            else:
                _thick_segments(road, x0, y0, cell, shape, lane.getWidth())
    for node in net.getNodes():
        shape = node.getShape()
        if shape:
            _polygon(road, x0, y0, cell, np.array(shape, dtype=np.float64)[:, :2] - offset)
    # precedence: crossings at road level over raised walking areas over the roadway
    heights = np.full((ny, nx), curb)
    heights[road] = 0.0
    heights[side] = curb
    heights[cross] = 0.0
    return Terrain(heights, cell, (x0, y0), side | cross, TerrainKind.CURB)
