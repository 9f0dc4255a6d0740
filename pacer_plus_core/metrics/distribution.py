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
    """Both feature sets standardised with the reference set's mean and std.

    Features constant in the reference (a geometric relation that never holds in walking, say)
    keep unit scale: dividing by Bailando's 1e-10 there would let one flip dominate FID by 1e20.
    """
    mu, sd = ref.mean(axis=0), ref.std(axis=0)
    sd = np.where(sd > 1e-6, sd, 1.0)
    return (gen - mu) / sd, (ref - mu) / sd


def fid(gen: np.ndarray, ref: np.ndarray) -> float:
    """Fréchet distance between Gaussian fits of two feature sets ``(N, D)`` (normalise first)."""
    import warnings

    mu_g, mu_r = gen.mean(axis=0), ref.mean(axis=0)
    cov_g, cov_r = np.cov(gen, rowvar=False), np.cov(ref, rowvar=False)
    with warnings.catch_warnings():  # few samples give singular covariances; the eps retry handles it
        warnings.simplefilter("ignore", linalg.LinAlgWarning)
        covmean = linalg.sqrtm(cov_g @ cov_r)
    if not np.isfinite(covmean).all():
        eye = np.eye(cov_g.shape[0]) * 1e-5
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", linalg.LinAlgWarning)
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


# Geometric ("manual") features: Müller-style boolean relations averaged over frames (32 values).
# Joint names follow the AIST++ feature list mapped onto our bodies; thresholds scale with the SMPL
# template's humerus length, shoulder width and hip width (metrics.md §3.1). Velocities use the
# sequence's own frame rate (the reference code assumes 120 fps).
_J = {"root": "Pelvis", "lhip": "L_Hip", "rhip": "R_Hip", "belly": "Torso", "lknee": "L_Knee", "rknee": "R_Knee",
      "spine": "Spine", "lankle": "L_Ankle", "rankle": "R_Ankle", "chest": "Chest", "ltoes": "L_Toe",
      "rtoes": "R_Toe", "neck": "Neck", "head": "Head", "lshoulder": "L_Shoulder", "rshoulder": "R_Shoulder",
      "lelbow": "L_Elbow", "relbow": "R_Elbow", "lwrist": "L_Wrist", "rwrist": "R_Wrist"}  # fmt: skip
_HL = float(np.linalg.norm(np.array([0.1991, 0.2368, -0.0181]) - np.array([0.4544, 0.2212, -0.0410])))
_SW = float(np.linalg.norm(np.array([0.1991, 0.2368, -0.0181]) - np.array([-0.1917, 0.2369, -0.0123])))
_HW = float(np.linalg.norm(np.array([0.0564, -0.3231, 0.0109]) - np.array([-0.0625, -0.3313, 0.0150])))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def geometric_features(pos: np.ndarray, fps: float) -> np.ndarray:
    """``(32,)`` geometric features of one sequence ``(T, 24, 3)``, z-up."""
    from pacer_plus_core import conventions as cv

    p = {k: pos[:, cv.BODY_INDEX[v]] for k, v in _J.items()}
    v = {k: np.gradient(x, 1.0 / fps, axis=0) for k, x in p.items()}
    t = pos.shape[0]
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (t, 3))
    zero = np.zeros((t, 3))
    ymin = np.zeros((t, 3))
    ymin[:, 2] = pos[..., 2].min(axis=1)

    def move(j1, j2, j4, thr):
        return np.sum((v[j4] - v[j1]) * _unit(p[j2] - p[j1]), -1) > thr

    def nmove(j1, j2, j3, j4, thr):
        n = _unit(np.cross(p[j2] - p[j1], p[j3] - p[j1]))
        return np.sum((v[j4] - v[j1]) * n, -1) > thr

    def plane(a, b, c, q, thr):
        n = _unit(np.cross(p[b] - p[a], p[c] - p[a]))
        return np.sum((p[q] - p[a]) * n, -1) > thr

    def nplane(n1, n2, a, q, thr):
        return np.sum((q - a) * _unit(n2 - n1), -1) > thr

    def angle(j1, j2, k1, k2, lo, hi):
        cos = np.sum(_unit(p[j2] - p[j1]) * _unit(p[k2] - p[k1]), -1)
        deg = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        return (deg > lo) & (deg < hi)

    def fast(j, thr):
        return np.linalg.norm(v[j], axis=-1) > thr

    f = [
        nmove("neck", "rhip", "lhip", "rwrist", 1.8 * _HL), nmove("neck", "lhip", "rhip", "lwrist", 1.8 * _HL),
        nplane(p["chest"], p["neck"], p["neck"], p["rwrist"], 0.2 * _HL),
        nplane(p["chest"], p["neck"], p["neck"], p["lwrist"], 0.2 * _HL),
        move("belly", "chest", "rwrist", 1.8 * _HL), move("belly", "chest", "lwrist", 1.8 * _HL),
        angle("relbow", "rshoulder", "relbow", "rwrist", 0, 110),
        angle("lelbow", "lshoulder", "lelbow", "lwrist", 0, 110),
        nplane(p["lshoulder"], p["rshoulder"], p["lwrist"], p["rwrist"], 2.5 * _SW),
        move("lwrist", "rwrist", "lwrist", 1.4 * _HL), move("rwrist", "root", "lwrist", 1.4 * _HL),
        move("lwrist", "root", "rwrist", 1.4 * _HL), fast("rwrist", 2.5 * _HL), fast("lwrist", 2.5 * _HL),
        plane("root", "lhip", "ltoes", "rankle", 0.38 * _HL), plane("root", "rhip", "rtoes", "lankle", 0.38 * _HL),
        nplane(zero, up, ymin, p["rankle"], 1.2 * _HL), nplane(zero, up, ymin, p["lankle"], 1.2 * _HL),
        nplane(p["lhip"], p["rhip"], p["lankle"], p["rankle"], 2.1 * _HW),
        angle("rknee", "rhip", "rknee", "rankle", 0, 110), angle("lknee", "lhip", "lknee", "lankle", 0, 110),
        fast("rankle", 2.5 * _HL), fast("lankle", 2.5 * _HL),
        angle("neck", "root", "rshoulder", "relbow", 25, 180), angle("neck", "root", "lshoulder", "lelbow", 25, 180),
        angle("neck", "root", "rhip", "rknee", 50, 180), angle("neck", "root", "lhip", "lknee", 50, 180),
        plane("rankle", "neck", "lankle", "root", 0.5 * _HL),
        (lambda c: (c > 70) & (c < 110))(np.degrees(np.arccos(np.clip(np.sum(_unit(p["neck"] - p["root"]) * up, -1),
                                                                        -1, 1)))),
        nplane(zero, -up, ymin, p["rwrist"], -1.2 * _HL), nplane(zero, -up, ymin, p["lwrist"], -1.2 * _HL),
        fast("root", 2.3 * _HL),
    ]  # fmt: skip
    return np.array([x.mean() for x in f], dtype=np.float64)
