"""Foot-ground metrics on sole points.

These are the UHC / PhysDiff vertex definitions with sole-box corners standing in for mesh
vertices (``shared/reference/metrics.md`` §3.4).

All inputs are world positions ``(T, K, 3)`` of K sole points, z-up, ground at ``ground`` (m).
"""

from __future__ import annotations

import numpy as np

CONTACT_HEIGHT = 0.02
"""A sole point counts as touching the ground below this height (m). UHC uses 0 on simulated
meshes; kinematic mocap retargeted to another skeleton floats by about a centimetre, so 2 cm."""


def lowest_point_height(soles: np.ndarray, ground: float | np.ndarray = 0.0) -> np.ndarray:
    """Height ``(T,)`` of the lowest sole point above the ground in each frame (m)."""
    return soles[..., 2].min(axis=-1) - ground


def foot_skate_mm(soles: np.ndarray, contact_height: float = CONTACT_HEIGHT, ground: float | np.ndarray = 0.0) -> float:
    """Mean horizontal displacement (mm per frame) of sole points in contact in two adjacent frames.

    Per frame pair, the displacement of the points in contact in both frames is averaged; frames
    without such points count as 0 (UHC's convention). Returns 0 for clips shorter than 2 frames.
    """
    if soles.shape[0] < 2:
        return 0.0
    h = soles[..., 2] - (np.asarray(ground)[..., None] if np.ndim(ground) else ground)
    both = (h[1:] < contact_height) & (h[:-1] < contact_height)
    disp = np.linalg.norm(soles[1:, :, :2] - soles[:-1, :, :2], axis=-1)
    counts = both.sum(axis=1)
    per_frame = np.where(counts > 0, (disp * both).sum(axis=1) / np.maximum(counts, 1), 0.0)
    return float(per_frame.mean() * 1000.0)


def penetration_mm(soles: np.ndarray, ground: float | np.ndarray = 0.0) -> float:
    """Mean depth (mm) of the lowest sole point below the ground, 0 for frames above it."""
    low = lowest_point_height(soles, ground)
    return float(np.maximum(0.0, -low).mean() * 1000.0)


def floating_mm(soles: np.ndarray, ground: float | np.ndarray = 0.0, tolerance: float = 0.005) -> float:
    """Mean height (mm) of the lowest sole point above ``tolerance`` (PhysDiff's 5 mm)."""
    low = lowest_point_height(soles, ground)
    return float(np.maximum(0.0, low - tolerance).mean() * 1000.0)
