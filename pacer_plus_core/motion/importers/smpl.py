"""AMASS-style SMPL ``.npz`` import, and video-derived poses with per-joint confidence.

SMPL and our body share topology and rest pose (T-pose), so no retargeting is needed, only a
change of axes: our body frame is SMPL's with (x, y, z)_ours = (z, x, y)_smpl (SMPL is y-up with
+x to the subject's left and +z forward). With that permutation P:

* joint rotations:  R_ours = P R_smpl Pᵀ;
* root:             G_ours = R_world · Pᵀ for a z-up world (AMASS), or P R_world Pᵀ for y-up;
* pelvis position:  trans + J0, J0 the SMPL pelvis rest position (SMPL rotates the root about J0).

Keys read: ``poses`` (T, ≥72) axis-angle in SMPL joint order, ``trans`` (T, 3), and
``mocap_framerate`` (AMASS) or ``fps``; optionally ``confidence`` (T, 24) in SMPL order, from
which joints below a threshold get mask 0 (the paper's real-world mode).
"""

from __future__ import annotations

import tokenize
import zipfile
import zlib
from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.clip import MotionClip, MotionError

P = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
"""Our body axes in SMPL body coordinates: v_ours = P @ v_smpl."""
Q_P = rot.matrix_to_quat(P)
SMPL_PELVIS_REST = np.array([-0.0018, -0.2233, 0.0282])
"""SMPL neutral mean-shape pelvis joint position (m, SMPL coordinates)."""
DEFAULT_CONFIDENCE_THRESHOLD = 0.5


def smpl_to_clip(
    poses: np.ndarray,
    trans: np.ndarray,
    fps: float,
    name: str,
    up: str = "z",
    confidence: np.ndarray | None = None,
    threshold: float = DEFAULT_CONFIDENCE_THRESHOLD,
    pelvis_rest: np.ndarray = SMPL_PELVIS_REST,
) -> MotionClip:
    """Convert SMPL parameters to a clip (arrays already validated for shape).

    Args:
        poses: ``(T, 72)`` axis-angle, SMPL joint order.
        trans: ``(T, 3)`` SMPL translation.
        fps: frame rate.
        name: clip name.
        up: the world's up axis in the data, ``"z"`` (AMASS) or ``"y"`` (most video estimators).
        confidence: optional ``(T, 24)`` per-joint confidence in SMPL order.
        threshold: joints with confidence below this get mask 0.
        pelvis_rest: SMPL pelvis rest position J0 for the subject's shape.
    """
    t = poses.shape[0]
    q_smpl = rot.quat_from_axis_angle(poses[:, :72].reshape(t, 24, 3))[:, list(cv.SMPL_TO_OURS)]
    q_p = np.broadcast_to(Q_P, (t, 4))
    local = rot.quat_mul(rot.quat_mul(Q_P, q_smpl), rot.quat_conjugate(Q_P))
    pelvis = trans + pelvis_rest
    if up == "z":
        local[:, 0] = rot.quat_mul(q_smpl[:, 0], rot.quat_conjugate(q_p))
    elif up == "y":
        local[:, 0] = rot.quat_mul(rot.quat_mul(q_p, q_smpl[:, 0]), rot.quat_conjugate(q_p))
        pelvis = pelvis @ P.T
    else:
        raise MotionError(f"clip {name!r}: up must be 'z' or 'y', got {up!r}")
    mask = None
    if confidence is not None:
        mask = confidence[:, list(cv.SMPL_TO_OURS)] >= threshold
    return MotionClip(name=name, fps=float(fps), root_pos=pelvis, local_rot=local, mask=mask)


def _read(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: np.asarray(data[k]) for k in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, SyntaxError, tokenize.TokenError, zlib.error, KeyError,
            MemoryError) as exc:  # a damaged archive or array header  # fmt: skip
        text = " ".join(str(exc).split())[:160]
        raise MotionError(f"{path}: not a readable .npz file ({type(exc).__name__}: {text})") from None


def _floats(data, key: str, path: Path) -> np.ndarray:
    """``data[key]`` as float64, or a ``MotionError`` naming the key (strings, objects, ...)."""
    try:
        return np.asarray(data[key]).astype(np.float64)
    except (TypeError, ValueError):
        raise MotionError(f"{path}: {key}: not numbers (dtype {np.asarray(data[key]).dtype})") from None


def load_smpl_npz(
    path: str | Path, up: str = "z", threshold: float = DEFAULT_CONFIDENCE_THRESHOLD, name: str | None = None
) -> MotionClip:
    """Import an AMASS-style (or video-derived, with ``confidence``) SMPL ``.npz``.

    Raises:
        MotionError: for unreadable files, missing keys, wrong shapes or non-finite values.
    """
    path = Path(path)
    data = _read(path)
    missing = [k for k in ("poses", "trans") if k not in data]
    if missing:
        raise MotionError(f"{path}: missing {', '.join(missing)} (keys present: {', '.join(sorted(data)) or 'none'})")
    poses, trans = _floats(data, "poses", path), _floats(data, "trans", path)
    if poses.ndim != 2 or poses.shape[1] < 72:
        raise MotionError(f"{path}: poses must be (T, >=72), got {poses.shape}")
    if trans.shape != (poses.shape[0], 3):
        raise MotionError(f"{path}: trans must be ({poses.shape[0]}, 3), got {trans.shape}")
    if poses.shape[0] == 0:
        raise MotionError(f"{path}: zero frames")
    if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(trans))):
        raise MotionError(f"{path}: NaN or infinite values in poses/trans")
    fps_key = next((k for k in ("mocap_framerate", "mocap_frame_rate", "fps") if k in data), None)
    if fps_key is None:
        raise MotionError(f"{path}: no frame rate (mocap_framerate or fps)")
    fps_values = _floats(data, fps_key, path).reshape(-1)
    if fps_values.size == 0 or not (np.isfinite(fps_values[0]) and fps_values[0] > 0):
        raise MotionError(f"{path}: {fps_key} must be a positive number")
    fps = float(fps_values[0])
    confidence = None
    if "confidence" in data:
        confidence = _floats(data, "confidence", path)
        if confidence.shape != (poses.shape[0], 24):
            raise MotionError(f"{path}: confidence must be ({poses.shape[0]}, 24), got {confidence.shape}")
        if not np.all(np.isfinite(confidence)):
            raise MotionError(f"{path}: NaN in confidence")
    try:
        clip = smpl_to_clip(poses, trans, fps, name or path.stem, up, confidence, threshold)
    except MotionError as exc:
        raise MotionError(f"{path}: {exc}") from None
    category = "video" if confidence is not None else "user"
    return clip.replace(source=f"SMPL npz {path.name}", category=category)
