"""Seeded synthetic track logs with their noise-free truth: for tests and benchmarks of the replay.

A scene mixes walkers (straight, with a turn), a stop-and-go walker, a group of two walking side by
side, and a person standing; observations come at ``rate`` Hz with Gaussian noise of ``noise`` m,
and some tracks lose the person for a while (occlusion gaps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacer_plus_core.tracks.readers import Track


def _walker(rng: np.random.Generator, t: np.ndarray, start: np.ndarray, heading: float, speed: float,
            turn_at: float | None = None, turn: float = 0.0) -> np.ndarray:  # fmt: skip
    h = np.where(t < (np.inf if turn_at is None else turn_at), heading, heading + turn)
    v = speed * np.stack([np.cos(h), np.sin(h)], 1)
    return start + np.concatenate([[[0.0, 0.0]], np.cumsum(v[:-1] * np.diff(t)[:, None], axis=0)])


def scene(seed: int = 0, walkers: int = 3, duration: float = 16.0, rate: float = 2.5,
          noise: float = 0.05, gaps: bool = True) -> tuple[list[Track], list[Track]]:  # fmt: skip
    """``(observed, truth)``: noisy tracks at ``rate`` Hz and the same people sampled at 30 Hz, noise-free.

    Person kinds: ``walk_k`` (straight or one 60° turn, 0.9-1.5 m/s), ``stopgo`` (walks 4 s, stands
    4 s, walks on), ``group_a`` / ``group_b`` (side by side 0.7 m apart), ``stand`` (stands throughout).
    """
    rng = np.random.default_rng(seed)
    fine = np.arange(0.0, duration + 1e-9, 1.0 / 30.0)
    truth: dict[str, np.ndarray] = {}
    for k in range(walkers):
        start = rng.uniform(-6, 6, 2)
        turn_at = rng.uniform(4, 10) if k % 2 else None
        truth[f"walk_{k}"] = _walker(rng, fine, start, rng.uniform(-np.pi, np.pi), rng.uniform(0.9, 1.5), turn_at,
                                     np.deg2rad(60.0) * rng.choice([-1, 1]))  # fmt: skip
    h = rng.uniform(-np.pi, np.pi)
    sp = np.where((fine > 4.0) & (fine < 8.0), 0.0, 1.1)
    d = np.concatenate([[0.0], np.cumsum(sp[:-1] * np.diff(fine))])
    truth["stopgo"] = rng.uniform(-3, 3, 2) + d[:, None] * np.array([np.cos(h), np.sin(h)])
    h = rng.uniform(-np.pi, np.pi)
    side = 0.35 * np.array([-np.sin(h), np.cos(h)])
    lead = _walker(rng, fine, rng.uniform(-4, 4, 2), h, 1.2)
    truth["group_a"], truth["group_b"] = lead + side, lead - side
    truth["stand"] = np.tile(rng.uniform(-5, 5, 2), (len(fine), 1))
    coarse = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    observed, exact = [], []
    for name, xy in truth.items():
        obs = np.stack([np.interp(coarse, fine, xy[:, 0]), np.interp(coarse, fine, xy[:, 1])], 1)
        obs = obs + rng.normal(0.0, noise, obs.shape)
        keep = np.ones(len(coarse), dtype=bool)
        if gaps and name in ("walk_0", "group_b"):  # occluded for 1.2 s: a gap to bridge
            keep &= ~((coarse > 6.0) & (coarse < 7.2))
        observed.append(Track(name, coarse[keep], obs[keep]))
        exact.append(Track(name, fine, xy))
    return observed, exact


def write_csv(tracks: list[Track], path: str | Path) -> Path:
    """Tracks as the generic CSV (``t,id,x,y``), rows sorted by time."""
    rows = sorted((float(t), tr.tid, float(x), float(y)) for tr in tracks for t, (x, y) in zip(tr.t, tr.xy,
                                                                                             strict=True))  # fmt: skip
    path = Path(path)
    path.write_text("t,id,x,y\n" + "".join(f"{t:.3f},{i},{x:.4f},{y:.4f}\n" for t, i, x, y in rows))
    return path
