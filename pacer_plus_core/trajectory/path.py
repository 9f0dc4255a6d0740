"""A timed 2-D path: where a pedestrian's root should be at each time.

Waypoints (m, world xy) with times (s), piecewise linear in between; before the first time the
pedestrian waits at the first point, after the last at the last. Heading is the direction of travel
(kept from the last moving segment while standing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class TrajectoryError(ValueError):
    """An unusable trajectory (NaN, too few points, times not increasing)."""


@dataclass(frozen=True)
class Trajectory:
    """Waypoints with times.

    Attributes:
        times: ``(N,)`` strictly increasing seconds.
        points: ``(N, 2)`` world xy (m).
    """

    times: np.ndarray
    points: np.ndarray

    def __post_init__(self) -> None:
        """Validate: finite, matching shapes, increasing times, at least one point."""
        times = np.asarray(self.times, dtype=np.float64).reshape(-1)
        points = np.asarray(self.points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] == 0:
            raise TrajectoryError(f"trajectory needs (N, 2) points with N >= 1, got shape {points.shape}")
        if times.shape[0] != points.shape[0]:
            raise TrajectoryError(f"{times.shape[0]} times for {points.shape[0]} points")
        if not (np.all(np.isfinite(points)) and np.all(np.isfinite(times))):
            raise TrajectoryError("trajectory has NaN or infinite values")
        if np.any(np.diff(times) <= 0):
            raise TrajectoryError("trajectory times must be strictly increasing")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "points", points)

    @staticmethod
    def from_waypoints(points, speed: float = 1.3, start_time: float = 0.0) -> Trajectory:
        """Walk through ``points`` at constant ``speed`` (m/s); repeated points are dropped.

        A single point is a pedestrian standing there.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[-1] != 2 or len(pts) == 0:
            raise TrajectoryError(f"waypoints must be (N, 2) with N >= 1, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise TrajectoryError("waypoints contain NaN or infinite values")
        if not (np.isfinite(speed) and speed > 0):
            raise TrajectoryError(f"speed must be positive, got {speed}")
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6])
        pts = pts[keep]
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        times = start_time + np.concatenate([[0.0], np.cumsum(seg) / speed])
        return Trajectory(times, pts)

    @property
    def duration(self) -> float:
        """Last time minus first time (s)."""
        return float(self.times[-1] - self.times[0])

    def position(self, t) -> np.ndarray:
        """World xy ``(..., 2)`` at times ``t`` (clamped to the path's ends)."""
        t = np.asarray(t, dtype=np.float64)
        if len(self.times) == 1:
            return np.broadcast_to(self.points[0], (*t.shape, 2)).copy()
        x = np.interp(t, self.times, self.points[:, 0])
        y = np.interp(t, self.times, self.points[:, 1])
        return np.stack([x, y], axis=-1)

    def heading(self, t) -> np.ndarray:
        """Direction of travel (rad) at times ``t``; 0 for a single point."""
        t = np.asarray(t, dtype=np.float64)
        if len(self.times) == 1:
            return np.zeros(t.shape)
        d = np.diff(self.points, axis=0)
        yaw = np.arctan2(d[:, 1], d[:, 0])
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(yaw) - 1)
        return yaw[seg]
