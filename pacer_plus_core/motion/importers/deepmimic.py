"""DeepMimic motion files (``humanoid3d_*.txt``): JSON, y-up, w-first quaternions, 44 floats a frame.

Format facts (``shared/motions/README.md``): frame = [duration, root pos (3), root quat (4),
chest, neck, right hip (quats), right knee (angle), right ankle, right shoulder (quats), right
elbow (angle), left hip, left knee, left ankle, left shoulder, left elbow]. Knees and elbows turn
about local +z. The rest pose (all identity) stands with the arms hanging; the character faces
+x with its right side on +z. Skeleton offsets are DeepMimic's ``humanoid3d.txt`` (metres).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.clip import MotionClip, MotionError, interpolate
from pacer_plus_core.motion.retarget import ARMS_DOWN_REFERENCE, JointMap, SourceMotion, retarget

FRAME_SIZE = 44

# (name, parent, offset in parent frame, slice of the frame vector or None for fixed, kind)
_JOINTS: tuple[tuple[str, int, tuple[float, float, float], int | None, str], ...] = (
    ("root", -1, (0.0, 0.0, 0.0), 4, "quat"),
    ("chest", 0, (0.0, 0.236151, 0.0), 8, "quat"),
    ("neck", 1, (0.0, 0.223894, 0.0), 12, "quat"),
    ("right_hip", 0, (0.0, 0.0, 0.084887), 16, "quat"),
    ("right_knee", 3, (0.0, -0.421546, 0.0), 20, "angle"),
    ("right_ankle", 4, (0.0, -0.409870, 0.0), 21, "quat"),
    ("right_shoulder", 1, (-0.02405, 0.2435, 0.18311), 25, "quat"),
    ("right_elbow", 6, (0.0, -0.274788, 0.0), 29, "angle"),
    ("right_wrist", 7, (0.0, -0.258947, 0.0), None, "fixed"),
    ("left_hip", 0, (0.0, 0.0, -0.084887), 30, "quat"),
    ("left_knee", 9, (0.0, -0.421546, 0.0), 34, "angle"),
    ("left_ankle", 10, (0.0, -0.409870, 0.0), 35, "quat"),
    ("left_shoulder", 1, (-0.02405, 0.2435, -0.18311), 39, "quat"),
    ("left_elbow", 12, (0.0, -0.274788, 0.0), 43, "angle"),
    ("left_wrist", 13, (0.0, -0.258947, 0.0), None, "fixed"),
)

JOINT_MAP = JointMap(
    bodies={
        "Pelvis": "root", "Chest": "chest", "Neck": "neck", "Head": "neck",
        "L_Hip": "left_hip", "L_Knee": "left_knee", "L_Ankle": "left_ankle",
        "R_Hip": "right_hip", "R_Knee": "right_knee", "R_Ankle": "right_ankle",
        "L_Shoulder": "left_shoulder", "L_Elbow": "left_elbow",
        "R_Shoulder": "right_shoulder", "R_Elbow": "right_elbow",
    },
    # DeepMimic has one spine joint; spread it over our three.
    blends={"Torso": ("Pelvis", "Chest", 1 / 3), "Spine": ("Pelvis", "Chest", 2 / 3)},
    our_reference=ARMS_DOWN_REFERENCE,
)


def _read_frames(path: Path) -> tuple[np.ndarray, bool]:
    try:
        doc = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MotionError(f"{path}: not a DeepMimic JSON file ({exc})") from None
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise MotionError(f"{path}: no 'Frames' list (not a DeepMimic motion file)")
    frames = doc["Frames"]
    if not isinstance(frames, list) or len(frames) == 0:
        raise MotionError(f"{path}: zero frames")
    bad = [i for i, f in enumerate(frames) if not isinstance(f, list) or len(f) != FRAME_SIZE]
    if bad:
        raise MotionError(f"{path}: frame {bad[0]} does not have {FRAME_SIZE} numbers")
    try:
        data = np.array(frames, dtype=np.float64)
    except (TypeError, ValueError):
        raise MotionError(f"{path}: non-numeric values in frames") from None
    if not np.all(np.isfinite(data)):
        raise MotionError(f"{path}: NaN or infinite values in frame {int(np.argwhere(~np.isfinite(data))[0, 0])}")
    return data, doc.get("Loop", "none") == "wrap"


def _local_rotations(data: np.ndarray) -> np.ndarray:
    t = data.shape[0]
    local = np.empty((t, len(_JOINTS), 4))
    for j, (_, _, _, start, kind) in enumerate(_JOINTS):
        if kind == "quat":
            local[:, j] = rot.quat_normalize(data[:, start : start + 4])  # several clips are not unit
        elif kind == "angle":
            local[:, j] = rot.quat_from_axis_angle(np.outer(data[:, start], [0.0, 0.0, 1.0]))
        else:
            local[:, j] = rot.quat_identity((t,))
    return local


def _fk(local: np.ndarray, root_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = local.shape[0]
    pos = np.empty((t, len(_JOINTS), 3))
    grot = np.empty_like(local)
    for j, (_, parent, offset, _, _) in enumerate(_JOINTS):
        if parent < 0:
            pos[:, j], grot[:, j] = root_pos, local[:, j]
        else:
            pos[:, j] = pos[:, parent] + rot.quat_apply(grot[:, parent], np.array(offset))
            grot[:, j] = rot.quat_mul(grot[:, parent], local[:, j])
    return pos, grot


def source_root_speed(data: np.ndarray) -> float:
    """Root path length over duration (m/s) of raw DeepMimic frames, on the ground plane (x, z)."""
    duration = float(data[:-1, 0].sum())
    path = np.linalg.norm(np.diff(data[:, [1, 3]], axis=0), axis=1).sum()
    return float(path / duration) if duration > 0 else 0.0


def load_deepmimic(path: str | Path, name: str | None = None) -> MotionClip:
    """Import a DeepMimic clip onto our skeleton, at its own frame rate (not ground-aligned).

    Raises:
        MotionError: for unreadable, truncated or malformed files, naming the file.
    """
    path = Path(path)
    data, looped = _read_frames(path)
    local = _local_rotations(data)
    pos, grot = _fk(local, data[:, 1:4])
    ref_local = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (1, len(_JOINTS), 1))
    ref_pos, ref_rot = _fk(ref_local, np.zeros((1, 3)))
    src = SourceMotion(tuple(j[0] for j in _JOINTS), pos, grot, ref_pos[0], ref_rot[0])
    our_local, root, scale = retarget(src, JOINT_MAP)
    durations = data[:, 0]
    dt = float(np.median(durations[:-1])) if len(durations) > 1 else 1.0 / 30.0
    if dt <= 0:
        raise MotionError(f"{path}: non-positive frame durations")
    times = np.concatenate([[0.0], np.cumsum(durations[:-1])])
    fps = round(1.0 / dt)
    if len(times) > 1 and not np.allclose(np.diff(times), dt, rtol=1e-3):
        # a few clips have one odd keyframe duration: resample onto a uniform grid
        n = int(np.floor(times[-1] * fps + 1e-6)) + 1
        root, our_local, _ = interpolate(times, root, our_local, np.arange(n) / fps)
    return MotionClip(
        name=name or path.stem.removeprefix("humanoid3d_"),
        fps=float(fps),
        root_pos=root,
        local_rot=our_local,
        source=f"DeepMimic {path.name}",
        loop=looped,
        meta={"retarget_scale": round(scale, 4), "source_root_speed_mps": round(source_root_speed(data), 4)},
    )
