"""A timed 2-D path: where a pedestrian's root should be at each time.

Waypoints (m, world xy) with times (s), piecewise linear in between; before the first time the
pedestrian waits at the first point, after the last at the last. Heading is the direction of travel
(kept from the last moving segment while standing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SPEED_RANGE = (0.05, 2.5)
"""Walking speeds the planner supports (m/s); requested speeds are clamped into it."""
MAX_COORD = 1.0e5
"""Largest accepted coordinate (m): beyond it float32 observations lose centimetres."""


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
    def from_waypoints(
        points,
        speed: float | list[float] | np.ndarray = 1.3,
        times: list[float] | np.ndarray | None = None,
        start_time: float = 0.0,
    ) -> Trajectory:
        """A trajectory through ``points`` (m).

        Args:
            points: ``(N, 2)`` waypoints. A single point is a pedestrian standing there.
            speed: walking speed (m/s), one value or one per segment (``N - 1``); speeds are
                clamped to ``SPEED_RANGE`` (documented clamp, no error).
            times: optional arrival time at every point (s, increasing); overrides ``speed``.
                A repeated point with a later time is a stop.
            start_time: time of the first point when ``times`` is not given.

        Raises:
            TrajectoryError: for NaN/inf, wrong shapes, coordinates beyond ``MAX_COORD`` or
                non-positive speeds.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[-1] != 2 or len(pts) == 0:
            raise TrajectoryError(f"waypoints must be (N, 2) with N >= 1, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise TrajectoryError("waypoints contain NaN or infinite values")
        if np.abs(pts).max() > MAX_COORD:
            raise TrajectoryError(f"waypoint coordinates beyond +-{MAX_COORD:g} m (use a local map frame)")
        if times is not None:
            times = np.asarray(times, dtype=np.float64).reshape(-1)
            if times.shape[0] != len(pts):
                raise TrajectoryError(f"{times.shape[0]} times for {len(pts)} waypoints")
            return Trajectory(times, pts)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6])
        speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), (max(len(pts) - 1, 1),)).copy()
        if not (np.all(np.isfinite(speeds)) and np.all(speeds > 0)):
            raise TrajectoryError(f"speeds must be positive, got {speed}")
        speeds = np.clip(speeds, *SPEED_RANGE)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        dt = seg / speeds[: len(seg)]
        t = start_time + np.concatenate([[0.0], np.cumsum(dt)])
        return Trajectory(t[keep], pts[keep])

    def smoothed(self, halfwidth: float, rate: float = 60.0, span: tuple[float, float] | None = None) -> Trajectory:
        """The path as a body can follow it: positions averaged over a window of ``±halfwidth`` s.

        A Hann window over time (normalised) turns an instant change of velocity — a corner, a stop,
        a change of pace — into one spread over ``2 * halfwidth`` seconds with a peak acceleration
        of ``|dv| / halfwidth``, and leaves straight constant-speed stretches unchanged (the window is
        symmetric). A corner is cut and a stop reached a little late: at a 180° reversal at speed
        ``v`` the smoothed point is ``0.30 * v * halfwidth`` m from the original. Before the first
        time a moving path is extended along its first segment (the planner starts such a path
        mid-stride), a standing start stays put; after the last time the path stands at its end.

        Args:
            halfwidth: half the window (s); 0 returns the path unchanged.
            rate: samples per second of the returned piecewise-linear path.
            span: only this time range ``(t0, t1)`` (s) is smoothed (a long path planned in pieces);
                outside it the returned path holds its ends.
        """
        if halfwidth <= 0 or len(self.times) == 1:
            return self
        n = max(round(halfwidth * rate), 1)
        lo, hi = self.times[0] - halfwidth, self.times[-1] + halfwidth
        if span is not None:
            lo, hi = max(lo, min(span[0], hi)), min(hi, max(span[1], lo))
        t = np.arange(lo, hi + 0.5 / rate, 1.0 / rate)
        if len(t) < 2:
            t = np.array([lo, lo + 1.0 / rate])
        tt = np.concatenate([t[0] - np.arange(n, 0, -1) / rate, t, t[-1] + np.arange(1, n + 1) / rate])
        pos = self.position(tt)
        before = tt < self.times[0]
        pos[before] += self.velocity(np.array([self.times[0]]))[0] * (tt[before, None] - self.times[0])
        w = np.cos(0.5 * np.pi * np.arange(-n, n + 1) / (n + 1)) ** 2
        w /= w.sum()
        out = np.stack([np.convolve(pos[:, k], w, mode="valid") for k in (0, 1)], axis=1)
        return Trajectory(t, out)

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

    def velocity(self, t) -> np.ndarray:
        """World xy velocity ``(..., 2)`` (m/s) at times ``t``; zero outside the path."""
        t = np.asarray(t, dtype=np.float64)
        if len(self.times) == 1:
            return np.zeros((*t.shape, 2))
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        v = np.diff(self.points, axis=0) / np.diff(self.times)[:, None]
        inside = (t >= self.times[0]) & (t < self.times[-1])
        return np.where(inside[..., None], v[seg], 0.0)

    def heading(self, t) -> np.ndarray:
        """Direction of travel (rad) at times ``t``; 0 for a single point."""
        t = np.asarray(t, dtype=np.float64)
        if len(self.times) == 1:
            return np.zeros(t.shape)
        d = np.diff(self.points, axis=0)
        moving = np.linalg.norm(d, axis=1) > 1e-6
        yaw = np.arctan2(d[:, 1], d[:, 0])
        # a stop (repeated point) keeps the heading of the last moving segment (or the next one)
        idx = np.arange(len(yaw))
        last = np.maximum.accumulate(np.where(moving, idx, -1))
        first_moving = int(np.argmax(moving)) if moving.any() else 0
        yaw = yaw[np.where(last >= 0, last, first_moving)] if moving.any() else np.zeros_like(yaw)
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(yaw) - 1)
        return yaw[seg]


TURN_IN_PLACE_S = 1.5
"""Seconds a pedestrian given a new path stands and turns before it walks off, for a half turn
(``turn_first``; less for less, none up to ``TURN_FREE``; 0: never)."""
TURN_FREE = np.pi / 4
"""A new path within this of the pedestrian's heading is walked on at once (a path that continues)."""


def turn_first(traj: Trajectory, heading: float, turn_s: float = TURN_IN_PLACE_S) -> Trajectory:
    """``traj`` with a stand at its first point (its times shifted by it) if it turns the pedestrian round.

    The stand grows from 0 at a turn of ``TURN_FREE`` to ``turn_s`` at a half turn.

    A new path for a pedestrian already on its feet rarely starts the way it faces: walked off at
    once, the fresh plan's root sets off along the new heading at full speed while the body still
    faces the old one (physics pedestrians fell 1.4–3.1 s after such a switch, training/lab/LOG.md
    2026-12-20). People turn on the spot first; so the path waits while the plan turns its standing
    pedestrian. ``heading``: the pedestrian's pelvis heading now (rad); the path's own is that of its
    first 0.3 m. A path that never moves that far, or one within ``TURN_FREE`` of the heading (a path
    re-published as the pedestrian walks it, the next stretch of a SUMO route), is returned as it is.
    """
    pts = np.asarray(traj.points, dtype=np.float64)
    far = np.flatnonzero(np.linalg.norm(pts - pts[0], axis=1) > 0.3)
    if turn_s <= 0.0 or len(far) == 0:
        return traj
    d = pts[far[0]] - pts[0]
    turn = abs((float(np.arctan2(d[1], d[0])) - heading + np.pi) % (2.0 * np.pi) - np.pi)
    hold = turn_s * max(turn - TURN_FREE, 0.0) / (np.pi - TURN_FREE)
    if hold < 1.0 / 30.0:
        return traj
    t0 = float(traj.times[0])
    return Trajectory(np.concatenate([[t0], traj.times + hold]), np.vstack([pts[:1], pts]))
