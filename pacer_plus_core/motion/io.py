"""Load a motion file of any supported format into a clip in our conventions, at 30 fps."""

from __future__ import annotations

import enum
from pathlib import Path

from pacer_plus_core import conventions as cv
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip, MotionError


class MotionFormat(enum.StrEnum):
    """Supported motion file formats."""

    AUTO = "auto"
    DEEPMIMIC = "deepmimic"
    BVH = "bvh"
    SMPL = "smpl"  # AMASS-style .npz, optionally with per-joint confidence (video-derived)
    LIBRARY = "library"  # our own .npz (one clip or many)


def detect_format(path: Path) -> MotionFormat:
    """Guess the format from the extension (and, for ``.npz``, the keys inside)."""
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        return MotionFormat.BVH
    if suffix in (".txt", ".json"):
        return MotionFormat.DEEPMIMIC
    if suffix == ".npz":
        import zipfile

        try:
            with zipfile.ZipFile(path) as zf:
                names = {n.removesuffix(".npy") for n in zf.namelist()}
        except (zipfile.BadZipFile, OSError) as exc:
            raise MotionError(f"{path}: not a readable .npz file ({exc})") from None
        return MotionFormat.LIBRARY if "local_rot" in names else MotionFormat.SMPL
    raise MotionError(f"{path}: unknown motion format {suffix!r}; use one of: bvh, txt (DeepMimic), npz")


def load_motion_file(
    path: str | Path,
    fmt: MotionFormat | str = MotionFormat.AUTO,
    *,
    fps: float = cv.CONTROL_HZ,
    ground_align: bool = True,
    up: str = "z",
    confidence_threshold: float = 0.5,
    bvh_reference: str = "first",
) -> MotionClip:
    """Import a motion file onto our skeleton, resampled to ``fps`` and ground-aligned.

    Raises:
        MotionError: for a missing, unreadable, truncated or malformed file (message names it).
    """
    path = Path(path)
    if not path.is_file():
        raise MotionError(f"{path}: no such file")
    fmt = MotionFormat(fmt)
    if fmt is MotionFormat.AUTO:
        fmt = detect_format(path)
    if fmt is MotionFormat.DEEPMIMIC:
        from pacer_plus_core.motion.importers.deepmimic import load_deepmimic

        clip = load_deepmimic(path)
    elif fmt is MotionFormat.BVH:
        from pacer_plus_core.motion.importers.bvh import load_bvh

        clip = load_bvh(path, reference=bvh_reference)
    elif fmt is MotionFormat.SMPL:
        from pacer_plus_core.motion.importers.smpl import load_smpl_npz

        clip = load_smpl_npz(path, up=up, threshold=confidence_threshold)
    else:
        from pacer_plus_core.motion.library import load_library

        clips = load_library(path)
        if len(clips) != 1:
            raise MotionError(f"{path}: holds {len(clips)} clips; load it with motion.library.load_library")
        return next(iter(clips.values()))
    clip = mc.resample(clip, fps)
    return mc.ground_align(clip) if ground_align else clip


def resolve_content(spec: str) -> tuple[MotionClip, cv.BodyPart | None]:
    """A content clip from a motion file path, a library clip name, or a text prompt.

    Returns the clip and the body part a text prompt names (None for files and clip names).
    """
    from pacer_plus_core.motion.library import get_clip

    if Path(spec).suffix.lower() in (".bvh", ".txt", ".json", ".npz"):
        return load_motion_file(spec), None
    try:
        return get_clip(spec), None
    except MotionError:
        from pacer_plus_core.motion.text import content_from_text

        c = content_from_text(spec)
        return c.clip, c.part
