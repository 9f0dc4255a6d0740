"""The motion-matching database: locomotion frames and their search features.

Features of frame i, in the heading frame of its root (Clavet's set, as in Holden's "Motion
Matching and The Road to Next-Gen Animation"): future root positions and facing directions
0.33, 0.67 and 1.0 s ahead, both ankles' positions and velocities, and the root velocity. Each group
is divided by its mean standard deviation and weighted, so one KD-tree distance ranks candidates.
"""

from __future__ import annotations

import hashlib
import logging
import os
import zipfile
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from scipy.ndimage import minimum_filter1d
from scipy.spatial import cKDTree

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.metrics import foot as foot_metrics
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.skeleton import LEG_BODIES, default_skeleton, forward_kinematics, sole_positions

log = logging.getLogger("pacer_plus.planner")

HORIZONS = (10, 20, 30)
"""Future sample offsets (frames at 30 fps)."""

PACE_HORIZONS = (3, 10, 20, 30)
"""Offsets (frames) over which ``MotionDatabase.future_dist`` measures how far a frame's root travels."""

DEFAULT_STYLES = ("walk", "turn", "jog", "run", "idle")
"""Clip styles in the default database; ``stealthy`` and ``zombie`` can be added."""

GROUP_WEIGHTS = {"traj_pos": 1.0, "traj_dir": 1.5, "feet_pos": 0.75, "feet_vel": 1.0, "hip_vel": 1.0}
_GROUP_SIZES = {"traj_pos": 2 * len(HORIZONS), "traj_dir": 2 * len(HORIZONS), "feet_pos": 6, "feet_vel": 6,
                "hip_vel": 3}  # fmt: skip
_FEET = (cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"])

QUICK_K = 8
"""``MotionDatabase.query_within`` asks for this many neighbours before it asks for all ``k``."""
MIN_LOOP_SECONDS = 6.0


def clip_style(name: str) -> str:
    """Style tag of a library locomotion clip from its name."""
    for style in ("stealthy", "zombie", "turn", "jog", "run", "idle"):
        if style in name:
            return style
    return "walk"


@dataclass(frozen=True)
class MotionDatabase:
    """Concatenated locomotion frames with features.

    Attributes:
        local_rot: ``(F, 24, 4)`` clip rotations.
        root_pos: ``(F, 3)`` clip root positions.
        yaw: ``(F,)`` root heading.
        segment: ``(F,)`` index of the source clip.
        has_next: ``(F,)`` frame i + 1 continues the same clip.
        searchable: ``(F,)`` the frame has its full future (a valid match target).
        features: ``(F, D)`` normalised, weighted features.
        scale: ``(D,)`` the per-dimension divisor used (raw / scale = features).
        contacts: ``(F, 2, 2)`` left / right foot's ankle / toe joint planted in the source clip.
        segment_skating: ``(S,)`` foot skating (mm/frame) of each source clip, the baseline a plan's
            skating is compared with.
        names: source clip names by segment.
        tree: KD-tree over the searchable frames' features.
        tree_index: database frame of each tree row.
        future_dist: ``(F, len(PACE_HORIZONS))`` how far (m) the clip's root travels over the next
            ``PACE_HORIZONS`` frames (clamped at the clip's end).
    """

    local_rot: np.ndarray
    root_pos: np.ndarray
    yaw: np.ndarray
    segment: np.ndarray
    has_next: np.ndarray
    searchable: np.ndarray
    features: np.ndarray
    scale: np.ndarray
    contacts: np.ndarray
    segment_skating: np.ndarray
    names: tuple[str, ...]
    tree: cKDTree
    tree_index: np.ndarray
    future_dist: np.ndarray

    @cached_property
    def rows(self) -> SimpleNamespace:
        """Per-frame columns as Python lists, for loops that read one frame at a time (the planner's).

        ``has_next``, ``segment``, ``future_dist`` (lists of ``len(PACE_HORIZONS)``), ``root_x``,
        ``root_y``, ``root_z``, ``yaw``, ``standing`` (the frame is from the idle clip).
        """
        standing = np.array([clip_style(n) == "idle" for n in self.names])[self.segment]
        return SimpleNamespace(has_next=self.has_next.tolist(), segment=self.segment.tolist(),
                               future_dist=self.future_dist.tolist(), root_x=self.root_pos[:, 0].tolist(),
                               root_y=self.root_pos[:, 1].tolist(), root_z=self.root_pos[:, 2].tolist(),
                               yaw=self.yaw.tolist(), standing=standing.tolist())  # fmt: skip

    @cached_property
    def sole_clearance(self) -> np.ndarray:
        """``(F, 2)`` height (m) of each foot's lowest sole point above the clip's ground."""
        skel = default_skeleton()
        soles = sole_positions(*forward_kinematics(self.local_rot, self.root_pos, bodies=LEG_BODIES))[..., 2]
        return np.stack([soles[:, skel.sole_foot == f].min(axis=1) for f in (0, 1)], axis=1)

    @property
    def num_frames(self) -> int:
        """Number of frames F."""
        return self.local_rot.shape[0]

    def query(self, feature: np.ndarray) -> tuple[int, float]:
        """Database frame nearest to a raw feature vector, and its (normalised) distance."""
        dist, row = self.tree.query(feature / self.scale)
        return int(self.tree_index[row]), float(dist)

    def query_within(self, feature: np.ndarray, lo: np.ndarray, hi: np.ndarray, k: int = 64) -> tuple[int, float]:
        """Like ``query``, among the ``k`` nearest frames whose ``future_dist`` lies in ``[lo, hi]`` (per horizon).

        When none of the ``k`` does, the one that misses the band by the fewest metres.

        The ``QUICK_K`` nearest are asked first: the pick is the first in distance order that
        misses least, so when one of them lies inside the band, nearer than the ``QUICK_K``-th and
        at a distance no other of them has, it is the pick among the ``k`` too (exact ties, as
        between frames of a held pose, come back in an order that depends on ``k``; those ask for
        all ``k``). A query for 8 neighbours costs half of one for 64.
        """
        scaled = feature / self.scale
        if k > QUICK_K and len(self.tree_index) > QUICK_K:
            dist, rows = self.tree.query(scaled, k=QUICK_K)
            frames = self.tree_index[rows]
            inside = np.flatnonzero(self._pace_miss(frames, lo, hi) <= 0.0)
            if len(inside):
                p = int(inside[0])
                if p + 1 < QUICK_K and dist[p] < dist[p + 1] and (p == 0 or dist[p - 1] < dist[p]):
                    return int(frames[p]), float(dist[p])
        dist, rows = self.tree.query(scaled, k=min(k, len(self.tree_index)))
        frames = self.tree_index[np.atleast_1d(rows)]
        dist = np.atleast_1d(dist)
        miss = self._pace_miss(frames, lo, hi)
        pick = int(np.argmin(miss))  # the nearest of those that miss least (argmin takes the first)
        return int(frames[pick]), float(dist[pick])

    def query_many(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``query`` of each row of ``features`` ``(R, D)``: frames ``(R,)`` and distances ``(R,)``."""
        dist, rows = self.tree.query(features / self.scale)
        return self.tree_index[rows], dist

    def query_within_many(self, features: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                          k: int = 64) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """``query_within`` of each row of ``features`` ``(R, D)`` with its band ``lo``, ``hi`` ``(R, P)``.

        The same picks as row-by-row calls (one tree search for all rows, then one for the rows the
        ``QUICK_K`` nearest do not settle). Returns frames ``(R,)`` and distances ``(R,)``.
        """
        scaled = features / self.scale
        frames_out = np.zeros(len(scaled), dtype=np.int64)
        dist_out = np.zeros(len(scaled))
        todo = np.arange(len(scaled))
        if k > QUICK_K and len(self.tree_index) > QUICK_K and len(scaled):
            dist, rows = self.tree.query(scaled, k=QUICK_K)
            frames = self.tree_index[rows]
            inside = self._pace_miss(frames, lo[:, None], hi[:, None]) <= 0.0
            p = np.argmax(inside, axis=1)  # the first inside (0 where none is)
            r = np.arange(len(scaled))
            nxt = np.minimum(p + 1, QUICK_K - 1)
            ok = inside[r, p] & (p + 1 < QUICK_K) & (dist[r, p] < dist[r, nxt])
            ok &= (p == 0) | (dist[r, np.maximum(p - 1, 0)] < dist[r, p])
            frames_out[ok], dist_out[ok] = frames[r, p][ok], dist[r, p][ok]
            todo = np.flatnonzero(~ok)
        if len(todo):
            dist, rows = self.tree.query(scaled[todo], k=min(k, len(self.tree_index)))
            dist, rows = dist.reshape(len(todo), -1), rows.reshape(len(todo), -1)
            frames = self.tree_index[rows]
            pick = np.argmin(self._pace_miss(frames, lo[todo, None], hi[todo, None]), axis=1)
            r = np.arange(len(todo))
            frames_out[todo], dist_out[todo] = frames[r, pick], dist[r, pick]
        return frames_out, dist_out

    def _pace_miss(self, frames: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Metres by which each frame's ``future_dist`` misses ``[lo, hi]``, summed over the horizons."""
        fd = self.future_dist[frames]
        return (np.maximum(lo - fd, 0.0) + np.maximum(fd - hi, 0.0)).sum(axis=-1)

    def query_start(self, feature: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> int:
        """A first frame for a plan, nearest on the path part of the features only.

        There is no current pose to continue; among the frames whose ``future_dist`` lies in
        ``[lo, hi]`` (or that miss it by the fewest metres).
        """
        n = 4 * len(HORIZONS)
        frames = self.tree_index
        miss = self._pace_miss(frames, lo, hi)
        dist = np.linalg.norm(self.features[frames, :n] - feature[:n] / self.scale[:n], axis=1)
        ok = np.flatnonzero(miss <= miss.min() + 1e-9)
        return int(frames[ok[np.argmin(dist[ok])]])

    def distance(self, feature: np.ndarray, frame: int) -> float:
        """Normalised feature distance from a raw feature vector to one database frame."""
        return float(np.linalg.norm(feature / self.scale - self.features[frame]))


def raw_features(local_rot: np.ndarray, root_pos: np.ndarray, fps: float) -> np.ndarray:
    """``(T, D)`` unnormalised features of a clip's frames (future terms clamp at the clip end)."""
    pos, _ = forward_kinematics(local_rot, root_pos)
    t = local_rot.shape[0]
    yaw = rot.heading_angle(local_rot[:, 0])
    inv = rot.quat_from_heading(-yaw)
    parts = []
    for h in HORIZONS:
        j = np.minimum(np.arange(t) + h, t - 1)
        d = root_pos[j] - root_pos
        d[:, 2] = 0.0
        parts.append(rot.quat_apply(inv, d)[:, :2])
    for h in HORIZONS:
        j = np.minimum(np.arange(t) + h, t - 1)
        parts.append(np.stack([np.cos(yaw[j] - yaw), np.sin(yaw[j] - yaw)], axis=1))
    feet = pos[:, list(_FEET)] - root_pos[:, None]
    parts.append(rot.quat_apply(inv[:, None], feet).reshape(t, 6))
    parts.append(rot.quat_apply(inv[:, None], mc.linear_velocity(pos[:, list(_FEET)], fps)).reshape(t, 6))
    parts.append(rot.quat_apply(inv, mc.linear_velocity(root_pos, fps)))
    return np.concatenate(parts, axis=1)


_TOES = (cv.BODY_INDEX["L_Toe"], cv.BODY_INDEX["R_Toe"])


def planted_joints(clip: MotionClip, speed: float = 0.25, lift: float = 0.02, window: float = 1.0) -> np.ndarray:
    """``(T, 2, 2)`` bool: [frame, foot, (ankle, toe)] joint resting on the ground.

    A joint rests when it moves slower than ``speed`` (m/s) within ``lift`` (m) of its resting
    height: the standing skeleton's, or the clip's own where its feet sit higher (the joint's
    lowest height within ``±window / 2`` s, which holds a stance of the same foot in any gait;
    several retargeted walks carry their feet 1-2 cm above the standing skeleton's, some by a
    different amount from step to step, and with the standing height alone their stance feet were
    labelled planted in 2-17 % of frames instead of ~40 %, so the foot lock let them slide:
    ``training/lab/LOG.md``, 2026-12-19). The ankle rests from heel strike to heel-off; the toe (ball)
    from then to toe-off.
    """
    skel = default_skeleton()
    pos, _ = forward_kinematics(clip.local_rot, clip.root_pos)
    stand_pos, _ = forward_kinematics(np.tile([1.0, 0, 0, 0], (1, cv.NUM_BODIES, 1)),
                                      np.array([[0.0, 0.0, skel.pelvis_height]]))  # fmt: skip
    out = np.zeros((clip.num_frames, 2, 2), dtype=bool)
    for k, joints in enumerate((_FEET, _TOES)):
        p = pos[:, list(joints)]
        v = np.linalg.norm(mc.linear_velocity(p, clip.fps)[..., :2], axis=-1)
        low = minimum_filter1d(p[..., 2], size=max(round(window * clip.fps), 1), axis=0, mode="nearest")
        rest = np.maximum(stand_pos[0, list(joints), 2], low)
        out[:, :, k] = (v < speed) & (p[..., 2] < rest + lift)
    return out


def _prepare(clips: list[MotionClip]) -> list[MotionClip]:
    out = []
    for c in clips:
        if c.loop and c.duration < MIN_LOOP_SECONDS:
            c = mc.loop(c, int(np.ceil(MIN_LOOP_SECONDS / max(c.duration, 1e-3))))
        out += [c, mc.mirror(c)]
    return out


def build_database(clips: list[MotionClip]) -> MotionDatabase:
    """Database over ``clips`` and their mirrors (short cyclic clips are looped first)."""
    prepared = _prepare(clips)
    feats, rots, roots, segs, nxt, search, contacts, skating = [], [], [], [], [], [], [], []
    for k, c in enumerate(prepared):
        skating.append(foot_metrics.foot_skate_mm(mc.soles(c)))
        t = c.num_frames
        feats.append(raw_features(c.local_rot, c.root_pos, c.fps))
        contacts.append(planted_joints(c))
        rots.append(c.local_rot)
        roots.append(c.root_pos)
        segs.append(np.full(t, k))
        nxt.append(np.arange(t) < t - 1)
        search.append(np.arange(t) < t - max(HORIZONS) - 1)
    raw = np.concatenate(feats)
    scale = np.empty(raw.shape[1])
    start = 0
    for group, size in _GROUP_SIZES.items():
        block = raw[:, start : start + size]
        scale[start : start + size] = (block.std(axis=0).mean() + 1e-6) / GROUP_WEIGHTS[group]
        start += size
    searchable = np.concatenate(search)
    features = raw / scale
    local_rot = np.concatenate(rots)
    return MotionDatabase(
        local_rot=local_rot, root_pos=np.concatenate(roots), yaw=rot.heading_angle(local_rot[:, 0]),
        segment=np.concatenate(segs), has_next=np.concatenate(nxt), searchable=searchable, features=features,
        scale=scale, contacts=np.concatenate(contacts), segment_skating=np.array(skating),
        names=tuple(c.name for c in prepared),
        tree=cKDTree(features[searchable]),
        tree_index=np.flatnonzero(searchable),
        future_dist=np.concatenate([_travel(c.root_pos) for c in prepared]),
    )  # fmt: skip


def _travel(root_pos: np.ndarray) -> np.ndarray:
    """``(T, len(PACE_HORIZONS))`` ground distance from each frame's root to its root that many frames later."""
    t = len(root_pos)
    out = [np.linalg.norm(root_pos[np.minimum(np.arange(t) + h, t - 1), :2] - root_pos[:, :2], axis=1)
           for h in PACE_HORIZONS]  # fmt: skip
    return np.stack(out, axis=1)


def _idle_clip() -> MotionClip:
    from pacer_plus_core.motion.gestures import gesture_clips

    idle = gesture_clips()["stand_idle"]
    return idle.replace(name="idle", mask=None, category="locomotion", loop=True)


def default_database(styles: tuple[str, ...] = DEFAULT_STYLES) -> MotionDatabase:
    """Database over the shipped locomotion of the given styles (plus standing idle), cached."""
    return _database_for(tuple(sorted(styles)))


@cache
def _database_for(styles: tuple[str, ...]) -> MotionDatabase:
    path = _cache_path(styles)
    db = _load(path) if path is not None else None
    if db is None:
        from pacer_plus_core.motion.library import library_clips

        clips = [c for c in library_clips("locomotion") if clip_style(c.name) in styles]
        if "idle" in styles:
            clips.append(_idle_clip())
        db = build_database(clips)
        if path is not None:
            _save(db, path)
    return db


CACHE_ENV = "PACER_PLUS_CACHE_DIR"
"""Where the built database is kept between processes (default ``~/.cache/pacer_plus``; ``off``: never)."""

CACHE_KEEP = 4
"""Cached databases kept (one per code version and style set; ~12 MB each)."""

_ARRAYS = ("local_rot", "root_pos", "yaw", "segment", "has_next", "searchable", "features", "scale", "contacts",
           "segment_skating", "tree_index", "future_dist")  # fmt: skip
_SOURCES = ("conventions.py", "rotations.py", "motion", "humanoid", "planner", "metrics")
"""What the database is made from: the library data and the code that builds it (part of the cache key)."""


def _cache_path(styles: tuple[str, ...]) -> Path | None:
    """The cache file of the database of ``styles``, named by a hash of everything it is made from.

    Building takes ~1 s (every process that plans paid it at its first plan, a node before it
    listens); loading ~0.05 s. Any change to the library or to the code below ``_SOURCES`` gives a
    new name, so a stale database is never loaded.
    """
    root = os.environ.get(CACHE_ENV, str(Path.home() / ".cache" / "pacer_plus"))
    if root == "off":
        return None
    pkg = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(repr((styles, _ARRAYS)).encode())
    for name in _SOURCES:
        base = pkg / name
        for f in sorted(base.rglob("*")) if base.is_dir() else [base]:
            if f.is_file() and (f.suffix in (".py", ".npz", ".json", ".yaml")):
                digest.update(str(f.relative_to(pkg)).encode() + f.read_bytes())
    return Path(root) / f"motion_db-{digest.hexdigest()[:20]}.npz"


def _save(db: MotionDatabase, path: Path) -> None:
    """Write ``db`` to ``path`` atomically; a cache that cannot be written is skipped (logged)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        with open(tmp, "wb") as f:
            np.savez(f, names=np.array(db.names), **{k: getattr(db, k) for k in _ARRAYS})
        os.replace(tmp, path)
        older = sorted(path.parent.glob("motion_db-*.npz"), key=lambda f: f.stat().st_mtime)[:-CACHE_KEEP]
        for f in older:  # databases of other code versions: the newest few stay
            f.unlink(missing_ok=True)
    except OSError as exc:
        log.info("motion database not cached at %s (%s)", path, exc)


def _load(path: Path) -> MotionDatabase | None:
    """The database cached at ``path`` (None when there is none or it cannot be read)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in _ARRAYS}
            names = tuple(str(n) for n in z["names"])
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    return MotionDatabase(**arrays, names=names,
                          tree=cKDTree(arrays["features"][arrays["searchable"]]))  # fmt: skip
