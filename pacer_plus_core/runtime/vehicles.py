"""Kinematic car boxes in each physics pedestrian's world: placement, contact and its count."""

from __future__ import annotations

import logging
from collections.abc import Callable

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.scene import PARKED, VEHICLE_CLEARANCE, VEHICLE_SIZE
from pacer_plus_core.runtime.pedestrian import Pedestrian
from pacer_plus_core.terrain import Terrain

log = logging.getLogger("pacer_plus.runtime")

NEAR_M = 25.0
"""Cars further than this from a pedestrian are not placed in its world."""


class Vehicles:
    """The cars of a ``Simulation``: ``slots`` boxes in each physics pedestrian's world.

    ``place`` moves the nearest cars into each world before its physics; ``release_on_contact``
    and ``count_contacts`` find the bodies a car touches (before and after the frame's physics) and
    call ``release(p, why)`` for them.
    """

    def __init__(self, slots: int, terrain: Terrain, release: Callable[[Pedestrian, str], None]) -> None:
        self.slots = slots
        self.terrain = terrain
        self.release = release
        self.boxes = np.zeros((0, 7))  # x, y, yaw, length, width, height, ground z
        self.contacts = 0
        """Contact onsets between a car box and a physics pedestrian so far."""

    def set(self, boxes: np.ndarray) -> None:
        """``(V, 3)`` centre x, y and yaw, or ``(V, 6)`` with length, width and height (m)."""
        boxes = np.asarray(boxes, dtype=np.float64)
        boxes = boxes.reshape(-1, boxes.shape[-1] if boxes.ndim > 1 and boxes.size else 3)
        if boxes.shape[1] == 3:
            boxes = np.column_stack([boxes, np.tile(VEHICLE_SIZE, (len(boxes), 1))])
        if boxes.shape[1] != 6 or not np.all(np.isfinite(boxes)) or np.any(boxes[:, 3:] <= 0):
            raise ValueError(f"vehicle boxes must be finite (V, 3) or (V, 6) with positive sizes, got {boxes.shape}")
        ground = self.terrain.height_at(boxes[:, :2]) if len(boxes) else np.zeros(0)
        self.boxes = np.column_stack([boxes, ground])

    def place(self, peds: list[Pedestrian]) -> None:
        """Put the nearest cars into each pedestrian's world (the rest parked out of reach)."""
        v = self.boxes
        for p in peds:
            d, m = p.data, p.model
            d.mocap_pos[:] = PARKED
            if not len(v):
                continue
            dist = np.linalg.norm(v[:, :2] - p.pos[0, :2], axis=1)
            near = np.argsort(dist)[: self.slots]
            near = near[dist[near] < NEAR_M]
            half = v[near, 3:6] / 2
            d.mocap_pos[: len(near)] = np.column_stack([v[near, :2], v[near, 6] + VEHICLE_CLEARANCE + half[:, 2]])
            d.mocap_quat[: len(near)] = rot.quat_from_heading(v[near, 2])
            gids = m.body_geomadr[m.body_mocapid >= 0][np.argsort(m.body_mocapid[m.body_mocapid >= 0])][: len(near)]
            m.geom_size[gids] = half
            m.geom_aabb[gids, 3:] = half
            m.geom_rbound[gids] = np.linalg.norm(half, axis=1)

    @staticmethod
    def touches(p: Pedestrian) -> bool:
        """Whether a car box touches (or is within contact margin of) the body in ``p``'s world now."""
        model, d = p.model, p.data
        geoms = d.contact.geom[: d.ncon]
        bodies = model.geom_bodyid[geoms] if len(geoms) else np.zeros((0, 2), dtype=int)
        car = bodies > cv.NUM_BODIES
        return bool(np.any(car.any(axis=1) & ~car.all(axis=1) & (bodies > 0).all(axis=1)))

    def release_on_contact(self, peds: list[Pedestrian]) -> None:
        """Before a frame's physics: collide the placed cars with each body and let go where they touch."""
        for p in peds:
            mujoco.mj_kinematics(p.model, p.data)  # the cars were just moved
            mujoco.mj_collision(p.model, p.data)
            p.touched = self.touches(p)
            if p.touched:
                self.release(p, "vehicle contact")

    def count_contacts(self, peds: list[Pedestrian], now: float) -> None:
        """After a frame's physics: flag the bodies a car touched this frame and count new contacts."""
        for p in peds:
            hit = p.touched or self.touches(p)  # before or after this frame's physics
            p.touched = False
            if hit:
                self.release(p, "vehicle contact")
                if not p.vehicle_contact:
                    self.contacts += 1
                    log.info("pedestrian %s hit by a vehicle at t=%.2f s", p.pid, now)
            p.vehicle_contact = hit
