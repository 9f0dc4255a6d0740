"""The compact motion-library file format, and the library shipped with the package.

One ``.npz`` (no pickle) holds many clips back to back:

* ``names (N,)``, ``starts (N + 1,)`` frame offsets, ``fps (N,)``;
* ``root_pos (F, 3) float32``; ``local_rot (F, 24, 4) int16`` (unit quaternions × 32767, about
  3e-5 resolution); ``mask (F, 24) uint8`` (1 where the clip has no mask);
* ``meta``: one JSON string with each clip's labels, category, source, licence, loop flag, extras.

A single imported clip is saved the same way (``pacer-plus motion import --out F.npz``).
"""

from __future__ import annotations

import json
import zipfile
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from pacer_plus_core.motion.clip import MotionClip, MotionError

FORMAT_VERSION = 1
_Q = 32767.0


def save_library(clips: list[MotionClip], path: str | Path) -> Path:
    """Write clips to one compressed ``.npz``; returns the path."""
    path = Path(path)
    if not clips:
        raise MotionError(f"{path}: no clips to save")
    names = [c.name for c in clips]
    if len(set(names)) != len(names):
        raise MotionError(f"{path}: duplicate clip names")
    starts = np.concatenate([[0], np.cumsum([c.num_frames for c in clips])]).astype(np.int64)
    meta = [
        {"labels": list(c.labels), "category": c.category, "source": c.source, "licence": c.licence,
         "loop": c.loop, "has_mask": c.mask is not None, "meta": c.meta}
        for c in clips
    ]  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path,
        format_version=np.int64(FORMAT_VERSION),
        names=np.array(names),
        starts=starts,
        fps=np.array([c.fps for c in clips], dtype=np.float64),
        root_pos=np.concatenate([c.root_pos for c in clips]).astype(np.float32),
        local_rot=np.rint(np.concatenate([c.local_rot for c in clips]) * _Q).astype(np.int16),
        mask=np.concatenate([c.full_mask() for c in clips]).astype(np.uint8),
        meta=np.array(json.dumps(meta)),
    )
    return path


def load_library(path: str | Path) -> dict[str, MotionClip]:
    """Read a library file into ``{name: clip}`` (insertion order kept).

    Raises:
        MotionError: for unreadable, truncated or inconsistent files, naming the file.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise MotionError(f"{path}: not a readable motion library ({exc})") from None
    required = ("names", "starts", "fps", "root_pos", "local_rot", "mask", "meta")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise MotionError(f"{path}: not a pacer_plus motion library (missing {', '.join(missing)})")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError as exc:
        raise MotionError(f"{path}: corrupt metadata ({exc})") from None
    names, starts = arrays["names"], arrays["starts"]
    if len(starts) != len(names) + 1 or len(meta) != len(names) or starts[-1] != len(arrays["root_pos"]):
        raise MotionError(f"{path}: inconsistent clip index")
    clips: dict[str, MotionClip] = {}
    for i, name in enumerate(names):
        a, b = int(starts[i]), int(starts[i + 1])
        m = meta[i]
        clips[str(name)] = MotionClip(
            name=str(name),
            fps=float(arrays["fps"][i]),
            root_pos=arrays["root_pos"][a:b].astype(np.float64),
            local_rot=arrays["local_rot"][a:b].astype(np.float64) / _Q,
            mask=arrays["mask"][a:b].astype(bool) if m.get("has_mask") else None,
            labels=tuple(m.get("labels", ())),
            category=m.get("category", "user"),
            source=m.get("source", ""),
            licence=m.get("licence", ""),
            loop=bool(m.get("loop", False)),
            meta=dict(m.get("meta", {})),
        )
    return clips


LIBRARY_FILE = "library.npz"


@cache
def shipped_library() -> dict[str, MotionClip]:
    """The motion library that ships inside the package.

    It is converted from the shared mocap by ``training/build_motion_library.py``; provenance and
    licences are in ``motion/data/PROVENANCE.md``.
    """
    ref = resources.files("pacer_plus_core.motion") / "data" / LIBRARY_FILE
    with resources.as_file(ref) as path:
        return load_library(path)


def library_clips(category: str | None = None) -> list[MotionClip]:
    """Shipped clips, optionally of one category (``locomotion``, ``skill``, ``gesture``)."""
    from pacer_plus_core.motion.gestures import gesture_clips

    clips = list(shipped_library().values()) + list(gesture_clips().values())
    return [c for c in clips if category is None or c.category == category]


def get_clip(name: str) -> MotionClip:
    """A shipped clip (mocap or gesture) by name.

    Raises:
        MotionError: listing close names when there is no such clip.
    """
    from difflib import get_close_matches

    from pacer_plus_core.motion.gestures import gesture_clips

    everything = {**shipped_library(), **gesture_clips()}
    if name in everything:
        return everything[name]
    close = get_close_matches(name, list(everything), n=5, cutoff=0.4)
    raise MotionError(f"no clip {name!r} in the library; closest: {', '.join(close) or 'none'}")
