"""Composite user content onto planned locomotion: masked joints take the content clip."""

from __future__ import annotations

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.align import AlignedContent


def composite(
    local_rot: np.ndarray,
    root_pos: np.ndarray,
    start_time: float,
    content: AlignedContent,
    part_mask: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Blend the content into the planned frames.

    Args:
        local_rot: ``(T, 24, 4)`` planned rotations (30 fps).
        root_pos: ``(T, 3)`` planned root.
        start_time: trajectory time of planned frame 0 (s).
        content: the aligned content clip with its blend envelope.
        part_mask: ``(24,)`` bodies the content drives (intersected with the clip's own mask).

    Returns:
        ``(local_rot, root_pos, content_mask (T, 24) bool, weight (T,))``. Masked bodies slerp to
        the content by the envelope weight; when the pelvis is masked (whole-body content) the root
        follows the content's aligned root as well. ``content_mask`` marks where content is shown.
    """
    t = local_rot.shape[0]
    c = content.clip
    times = start_time + np.arange(t) / cv.CONTROL_HZ
    k = np.rint((times - content.start_time) * c.fps).astype(int)
    active = (k >= 0) & (k < c.num_frames)
    kk = np.clip(k, 0, c.num_frames - 1)
    weight = np.where(active, content.weight[kk], 0.0)
    mask = np.asarray(part_mask, dtype=bool)[None] & c.full_mask()[kk] & active[:, None]
    w = np.where(mask, weight[:, None], 0.0)
    out = local_rot.copy()
    out[:, 1:] = rot.quat_slerp(local_rot[:, 1:], c.local_rot[kk, 1:], w[:, 1:])
    root = root_pos.copy()
    if np.any(mask[:, 0]):
        out[:, 0] = rot.quat_slerp(local_rot[:, 0], c.local_rot[kk, 0], w[:, 0])
        root = root_pos + (c.root_pos[kk] - root_pos) * w[:, :1]
    return out, root, mask & (weight[:, None] > 0), weight
