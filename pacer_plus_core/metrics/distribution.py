"""Motion-distribution metrics: kinetic features, FID and diversity (AIST++ / Bailando; metrics.md §3.1).

Kinetic features per sequence: for each joint, mean horizontal and vertical kinetic energy of the
window-averaged velocity and the mean magnitude of the window-averaged acceleration (72 values for
24 joints). Sequences here are z-up (the reference is y-up: "horizontal" is x-y here).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg


def _window_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Average over t-window..t+window, clipped at the ends, along axis 0."""
    out = np.empty_like(x)
    for t in range(len(x)):
        out[t] = x[max(0, t - window) : t + window + 1].mean(axis=0)
    return out


def kinetic_features(pos: np.ndarray, fps: float, window: int = 2) -> np.ndarray:
    """``(3 J,)`` kinetic features of one sequence ``(T, J, 3)`` (positions minus the first root)."""
    pos = pos - pos[:1, :1]
    dt = 1.0 / fps
    vel = _window_mean(np.diff(pos, axis=0) / dt, window)
    acc = _window_mean(np.diff(pos, n=2, axis=0) / dt**2, window)
    horizontal = np.mean(np.sum(vel[..., :2] ** 2, axis=-1), axis=0)
    vertical = np.mean(vel[..., 2] ** 2, axis=0)
    energy = np.mean(np.linalg.norm(acc, axis=-1), axis=0)
    return np.stack([horizontal, vertical, energy], axis=1).reshape(-1)


def normalise(gen: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both feature sets standardised with the reference set's mean and std."""
    mu, sd = ref.mean(axis=0), ref.std(axis=0)
    return (gen - mu) / (sd + 1e-10), (ref - mu) / (sd + 1e-10)


def fid(gen: np.ndarray, ref: np.ndarray) -> float:
    """Fréchet distance between Gaussian fits of two feature sets ``(N, D)`` (normalise first)."""
    mu_g, mu_r = gen.mean(axis=0), ref.mean(axis=0)
    cov_g, cov_r = np.cov(gen, rowvar=False), np.cov(ref, rowvar=False)
    covmean = linalg.sqrtm(cov_g @ cov_r)
    if not np.isfinite(covmean).all():
        eye = np.eye(cov_g.shape[0]) * 1e-5
        covmean = linalg.sqrtm((cov_g + eye) @ (cov_r + eye))
    covmean = np.real(covmean)
    return float(np.sum((mu_g - mu_r) ** 2) + np.trace(cov_g + cov_r - 2.0 * covmean))


def diversity(features: np.ndarray) -> float:
    """Mean Euclidean distance over all pairs i < j (Bailando's convention)."""
    n = len(features)
    if n < 2:
        return 0.0
    d = np.linalg.norm(features[:, None] - features[None], axis=-1)
    return float(d[np.triu_indices(n, k=1)].mean())
