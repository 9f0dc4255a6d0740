"""From logged tracks to timed trajectories a pedestrian can walk.

A logged centroid is noisy (annotation jitter of a few centimetres), sampled at 2-10 Hz, has gaps
where the person was occluded, and stands still only in the sense that its noise averages to a
point. ``to_trajectories`` turns each track into one or more ``Trajectory`` objects:

1. window (log seconds) and map transform (``x' = scale · R(yaw) · p + offset``);
2. split where the log loses the person for longer than ``max_gap_s``; shorter gaps are bridged
   by linear interpolation;
3. resampled at ``rate`` Hz and smoothed with a Gaussian of ``smooth_s`` (scipy);
4. **stops kept**: where the smoothed speed stays below ``stop_speed`` for at least ``min_stop_s``
   the person stands at the median of the observations there (no creeping);
5. speeds above ``max_speed`` (what a walking body can do) are clamped — the body falls behind
   and catches up — with a warning naming the track.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from pacer_plus_core.tracks.readers import Track, TrackError
from pacer_plus_core.trajectory import Trajectory


@dataclass(frozen=True)
class TrackConfig:
    """How tracks become trajectories (module docstring).

    Attributes:
        rate: resampling rate of the trajectories (Hz).
        smooth_s: standard deviation of the Gaussian smoothing (s; 0: none).
        stop_speed: below this smoothed speed (m/s) a person may be standing.
        min_stop_s: a stop lasts at least this long (s); shorter slow stretches are walked.
        max_gap_s: gaps in a track up to this long (s) are bridged; longer ones split it.
        max_speed: the fastest a replayed body moves (m/s).
        min_duration_s: tracks (pieces) shorter than this are dropped with a warning, except a
            person seen at one place (kept standing for ``min_duration_s``).
        transform: ``(x, y, yaw, scale)`` from the log's frame into the map frame (m, rad).
        window: ``(start, end)`` in log seconds, or None for everything.
        max_tracks: replay at most this many tracks (the earliest), or None for all.
    """

    rate: float = 10.0
    smooth_s: float = 0.4
    stop_speed: float = 0.2
    min_stop_s: float = 0.8
    max_gap_s: float = 2.0
    max_speed: float = 2.5
    min_duration_s: float = 1.0
    transform: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    window: tuple[float, float] | None = None
    max_tracks: int | None = None

    def __post_init__(self) -> None:
        checks = {"rate": self.rate > 0, "smooth_s": self.smooth_s >= 0, "stop_speed": self.stop_speed >= 0,
                  "min_stop_s": self.min_stop_s >= 0, "max_gap_s": self.max_gap_s > 0,
                  "max_speed": self.max_speed > 0, "min_duration_s": self.min_duration_s > 0,
                  "transform": len(self.transform) == 4 and bool(np.all(np.isfinite(self.transform)))
                  and self.transform[3] > 0,
                  "window": self.window is None or (len(self.window) == 2 and self.window[0] < self.window[1]),
                  "max_tracks": self.max_tracks is None or self.max_tracks >= 1}  # fmt: skip
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"track settings out of range: {', '.join(bad)} ({self})")


@dataclass(frozen=True)
class ReplayPath:
    """One replayed person (a piece of a track between long gaps).

    Attributes:
        pid: pedestrian id (the track's, with ``.k`` for the k-th piece after a split).
        tid: the log's id.
        start: when it appears (s from the replay's start).
        trajectory: the path to walk, times from 0 at ``start``.
        standing: the person never walks (one stop over the whole piece).
    """

    pid: str
    tid: str
    start: float
    trajectory: Trajectory
    standing: bool


def transform_xy(xy: np.ndarray, transform: tuple[float, float, float, float]) -> np.ndarray:
    """``(N, 2)`` log positions into the map frame: ``scale · R(yaw) · p + (x, y)``."""
    x, y, yaw, scale = transform
    c, s = np.cos(yaw), np.sin(yaw)
    p = np.asarray(xy, dtype=np.float64) * scale
    return np.stack([c * p[:, 0] - s * p[:, 1] + x, s * p[:, 0] + c * p[:, 1] + y], axis=1)


def _pieces(t: np.ndarray, max_gap: float) -> list[slice]:
    cut = np.flatnonzero(np.diff(t) > max_gap) + 1
    bounds = [0, *cut.tolist(), len(t)]
    return [slice(a, b) for a, b in itertools.pairwise(bounds)]


def _stops(speed: np.ndarray, cfg: TrackConfig) -> list[tuple[int, int]]:
    """Index ranges ``[a, b)`` of the resampled path where the person stands."""
    slow = speed < cfg.stop_speed
    runs, k = [], 0
    need = max(1, round(cfg.min_stop_s * cfg.rate))
    while k < len(slow):
        if not slow[k]:
            k += 1
            continue
        j = k
        while j < len(slow) and slow[j]:
            j += 1
        if j - k >= need:
            runs.append((k, j))
        k = j
    return runs


def _clamp_speed(p: np.ndarray, dt: float, vmax: float) -> tuple[np.ndarray, float]:
    """Positions whose steps never exceed ``vmax · dt``, and the fastest speed asked for.

    Where the log asks for more, the body lags and then catches up.
    """
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    fastest = float(steps.max() / dt) if len(steps) else 0.0
    if fastest <= vmax:
        return p, fastest
    out = p.copy()
    limit = vmax * dt
    for k in range(1, len(out)):
        d = p[k] - out[k - 1]
        n = float(np.linalg.norm(d))
        out[k] = p[k] if n <= limit else out[k - 1] + d * (limit / n)
    return out, fastest


def _piece_path(t: np.ndarray, xy: np.ndarray, cfg: TrackConfig, name: str,
                warnings: list[str]) -> tuple[Trajectory, bool]:  # fmt: skip
    """One gap-free piece (log times ``t``, map positions ``xy``) as a trajectory from time 0."""
    dt = 1.0 / cfg.rate
    n = max(2, int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    ts = t[0] + np.arange(n) * dt
    ts[-1] = min(ts[-1], t[-1]) if n > 2 else t[0] + max(t[-1] - t[0], cfg.min_duration_s)
    p = np.stack([np.interp(ts, t, xy[:, 0]), np.interp(ts, t, xy[:, 1])], axis=1)
    if cfg.smooth_s > 0 and n > 2:
        p = gaussian_filter1d(p, sigma=cfg.smooth_s * cfg.rate, axis=0, mode="nearest")
    speed = np.linalg.norm(np.gradient(p, dt, axis=0), axis=1) if n > 2 else np.zeros(n)
    stops = _stops(speed, cfg)
    for a, b in stops:  # a standing person stands at one point: the median of what was observed there
        seen = (t >= ts[a] - 0.5 * dt) & (t <= ts[b - 1] + 0.5 * dt)
        p[a:b] = np.median(xy[seen], axis=0) if seen.any() else np.median(p[a:b], axis=0)
    p, fastest = _clamp_speed(p, dt, cfg.max_speed)
    if fastest > cfg.max_speed:
        warnings.append(f"track {name}: speeds up to {fastest:.1f} m/s clamped to {cfg.max_speed:g} m/s "
                        "(the body lags, then catches up)")  # fmt: skip
    standing = len(stops) == 1 and stops[0] == (0, n)
    return Trajectory(ts - ts[0], p), standing


def to_trajectories(tracks: list[Track], cfg: TrackConfig = TrackConfig()) -> tuple[list[ReplayPath], list[str]]:
    """The replayed people of ``tracks`` and the warnings met (module docstring).

    Times count from the replay's start: the window's start, else the earliest observation kept.

    Raises:
        TrackError: nothing is left to replay (empty window, every track too short).
    """
    warnings: list[str] = []
    kept: list[tuple[str, np.ndarray, np.ndarray]] = []
    for tr in tracks:
        t, xy = tr.t, tr.xy
        if cfg.window is not None:
            inside = (t >= cfg.window[0]) & (t <= cfg.window[1])
            t, xy = t[inside], xy[inside]
        if len(t):
            kept.append((tr.tid, t, transform_xy(xy, cfg.transform)))
    if not kept:
        raise TrackError("no observations inside the window" if cfg.window else "no observations")
    kept.sort(key=lambda k: float(k[1][0]))
    if cfg.max_tracks is not None:
        kept = kept[: cfg.max_tracks]
    t0 = cfg.window[0] if cfg.window is not None else min(float(k[1][0]) for k in kept)
    out: list[ReplayPath] = []
    for tid, t, xy in kept:
        pieces = _pieces(t, cfg.max_gap_s)
        for k, sl in enumerate(pieces):
            name = tid if len(pieces) == 1 else f"{tid}.{k}"
            pt, pxy = t[sl], xy[sl]
            if len(pt) >= 2 and pt[-1] - pt[0] < cfg.min_duration_s:
                warnings.append(f"track {name}: {pt[-1] - pt[0]:.2f} s long, shorter than "
                                f"{cfg.min_duration_s:g} s: dropped")  # fmt: skip
                continue
            if len(pt) == 1:  # seen once: standing there
                pt, pxy = np.array([pt[0], pt[0] + cfg.min_duration_s]), np.repeat(pxy, 2, axis=0)
            traj, standing = _piece_path(pt, pxy, cfg, name, warnings)
            pid = "".join(ch if ch.isalnum() or ch in "_-." else "_" for ch in name)
            out.append(ReplayPath(pid, tid, float(pt[0] - t0), traj, standing))
    if not out:
        raise TrackError("every track is shorter than min_duration_s")
    return out, warnings
