"""Tracking metrics (PHC / SMPLSim ``smpl_eval`` conventions; ``shared/reference/metrics.md`` §3.3).

Inputs are world joint positions ``(T, J, 3)`` in metres; outputs are in the units named.
"""

from __future__ import annotations

import numpy as np


def _mask(mask: np.ndarray | None, shape: tuple[int, int]) -> np.ndarray:
    return np.ones(shape, dtype=bool) if mask is None else np.broadcast_to(np.asarray(mask, dtype=bool), shape)


def mpjpe_mm(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None, root_relative: bool = True) -> float:
    """Mean per-joint position error (mm) over masked joints.

    Args:
        pred, gt: ``(T, J, 3)``.
        mask: ``(J,)`` or ``(T, J)`` joints to include (default all).
        root_relative: subtract joint 0 (the pelvis) in each frame first (PHC's ``mpjpe_l``);
            False gives the global error (``mpjpe_g``).
    """
    if root_relative:
        pred, gt = pred - pred[:, :1], gt - gt[:, :1]
    m = _mask(mask, pred.shape[:2])
    err = np.linalg.norm(pred - gt, axis=-1)
    return float(err[m].mean() * 1000.0) if m.any() else float("nan")


def velocity_error_mm(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean ‖Δpred − Δgt‖ over consecutive frames (mm/frame)."""
    if len(pred) < 2:
        return 0.0
    m = _mask(mask, pred.shape[:2])[1:]
    err = np.linalg.norm(np.diff(pred, axis=0) - np.diff(gt, axis=0), axis=-1)
    return float(err[m].mean() * 1000.0) if m.any() else float("nan")


def acceleration_error_mm(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean ‖(p_{t+2} − 2p_{t+1} + p_t) − (same for gt)‖ (mm/frame²)."""
    if len(pred) < 3:
        return 0.0
    m = _mask(mask, pred.shape[:2])[2:]
    err = np.linalg.norm(np.diff(pred, n=2, axis=0) - np.diff(gt, n=2, axis=0), axis=-1)
    return float(err[m].mean() * 1000.0) if m.any() else float("nan")


def jitter(pos: np.ndarray, fps: float) -> float:
    """Mean jerk ‖p_{t+3} − 3p_{t+2} + 3p_{t+1} − p_t‖ · fps³ (m/s³, AvatarPoser's ``pred_jitter``)."""
    if len(pos) < 4:
        return 0.0
    jerk = pos[3:] - 3 * pos[2:-1] + 3 * pos[1:-2] - pos[:-3]
    return float(np.linalg.norm(jerk, axis=-1).mean() * fps**3)


def trajectory_error_m(root_xy: np.ndarray, target_xy: np.ndarray) -> float:
    """Mean 2-D distance of the root to the commanded path (m)."""
    return float(np.linalg.norm(root_xy - target_xy, axis=-1).mean())


def tracking_success(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None, threshold: float = 0.5) -> bool:
    """PHC's rule: fails if in any frame the mean masked-joint distance exceeds ``threshold`` (m)."""
    m = _mask(mask, pred.shape[:2])
    err = np.linalg.norm(pred - gt, axis=-1)
    per_frame = np.where(m.any(axis=1), (err * m).sum(axis=1) / np.maximum(m.sum(axis=1), 1), 0.0)
    return bool(np.all(per_frame <= threshold))
