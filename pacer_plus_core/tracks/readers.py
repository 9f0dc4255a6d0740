"""Readers of logged 2-D pedestrian tracks: a generic CSV, ETH/BIWI ``obsmat.txt``, TrajNet++ ``.ndjson``.

Every reader returns ``Track`` objects in the log's own frame and units (metres, seconds) and
raises ``TrackError`` naming the file, the line and the field of the first malformed entry.

Formats:

* **csv** — a header row naming the columns, then one observation per row. Required columns
  ``t`` (s), ``id``, ``x``, ``y`` (m); optional ``heading`` (rad, read and kept, not needed by the
  replay). Extra columns are ignored. Separator ``,`` (``;`` and tabs are detected).
* **eth** — the ETH / BIWI ``obsmat.txt`` layout: whitespace-separated rows of eight numbers
  ``frame id pos_x pos_z pos_y v_x v_z v_y`` (metres, ``pos_z`` is height and ignored); time is
  ``frame / fps`` with the recording's frame rate given (``fps``; the ETH recordings run at 25).
* **trajnet** — TrajNet++ ``.ndjson``: one JSON object per line, ``{"scene": {...}}`` records
  (``fps`` taken from the first scene that has one, else ``fps``) and
  ``{"track": {"f": frame, "p": id, "x": x, "y": y}}`` records; time is ``f / fps``.
"""

from __future__ import annotations

import csv
import enum
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class TrackError(ValueError):
    """A malformed track file: ``FILE:LINE: field: reason``."""


class TrackFormat(enum.StrEnum):
    """The supported track-log formats."""

    CSV = "csv"
    ETH = "eth"
    TRAJNET = "trajnet"


@dataclass(frozen=True)
class Track:
    """One person's observations, sorted by time.

    Attributes:
        tid: the log's id of the person.
        t: ``(N,)`` seconds, strictly increasing.
        xy: ``(N, 2)`` positions (m, the log's frame).
    """

    tid: str
    t: np.ndarray
    xy: np.ndarray


MAX_ROWS = 5_000_000
"""Observations read at most from one file (a larger log is refused, not read into memory)."""


def _number(text, where: str, fld: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise TrackError(f"{where}: {fld}: not a number ({text!r})") from None
    if not math.isfinite(value):
        raise TrackError(f"{where}: {fld}: not finite ({text!r})")
    return value


def _group(rows: list[tuple[str, float, float, float]], path: Path) -> list[Track]:
    """Rows ``(id, t, x, y)`` into tracks; a repeated time of one id keeps the first observation."""
    if not rows:
        raise TrackError(f"{path}: no observations")
    by_id: dict[str, list[tuple[float, float, float]]] = {}
    for tid, t, x, y in rows:
        by_id.setdefault(tid, []).append((t, x, y))
    tracks = []
    for tid, obs in by_id.items():
        a = np.array(sorted(obs, key=lambda o: o[0]), dtype=np.float64)
        keep = np.concatenate([[True], np.diff(a[:, 0]) > 1e-9])
        tracks.append(Track(tid, a[keep, 0], a[keep, 1:3]))
    return sorted(tracks, key=lambda tr: (float(tr.t[0]), tr.tid))


def _check_size(n: int, path: Path) -> None:
    if n > MAX_ROWS:
        raise TrackError(f"{path}: more than {MAX_ROWS} observations; split the log")


def read_csv(path: str | Path) -> list[Track]:
    """A generic CSV track log (module docstring)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8", errors="replace")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise TrackError(f"{path}:1: header: missing (a row naming the columns t, id, x, y)")
    try:
        dialect = csv.Sniffer().sniff(lines[0], delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    reader = csv.reader(lines, dialect)
    header = [h.strip().lower() for h in next(reader)]
    missing = [c for c in ("t", "id", "x", "y") if c not in header]
    if missing:
        raise TrackError(f"{path}:1: header: missing column(s) {', '.join(missing)} (have {', '.join(header)})")
    col = {c: header.index(c) for c in ("t", "id", "x", "y")}
    rows = []
    for k, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        where = f"{path}:{k}"
        if len(row) < len(header):
            raise TrackError(f"{where}: row: {len(row)} columns, the header names {len(header)}")
        tid = row[col["id"]].strip()
        if not tid:
            raise TrackError(f"{where}: id: empty")
        rows.append((tid, *(_number(row[col[c]], where, c) for c in ("t", "x", "y"))))
        _check_size(len(rows), path)
    return _group(rows, path)


def read_eth(path: str | Path, fps: float = 25.0) -> list[Track]:
    """An ETH / BIWI ``obsmat.txt`` (module docstring); ``fps`` is the recording's frame rate."""
    path = Path(path)
    if not (math.isfinite(fps) and fps > 0):
        raise TrackError(f"{path}: fps: must be a positive number, got {fps!r}")
    names = ("frame", "id", "pos_x", "pos_z", "pos_y", "v_x", "v_z", "v_y")
    rows = []
    with path.open(encoding="utf-8", errors="replace") as f:
        for k, line in enumerate(f, start=1):
            cells = line.split()
            if not cells:
                continue
            where = f"{path}:{k}"
            if len(cells) != 8:
                raise TrackError(f"{where}: row: {len(cells)} numbers, the obsmat layout has 8 ({' '.join(names)})")
            vals = [_number(c, where, n) for c, n in zip(cells, names, strict=True)]
            pid = vals[1]
            rows.append((f"{int(pid)}" if pid == int(pid) else f"{pid:g}", vals[0] / fps, vals[2], vals[4]))
            _check_size(len(rows), path)
    return _group(rows, path)


def read_trajnet(path: str | Path, fps: float | None = None) -> list[Track]:
    """A TrajNet++ ``.ndjson`` (module docstring); ``fps`` overrides the scenes' (default 2.5)."""
    path = Path(path)
    rate = fps
    rows = []
    frames: list[tuple[str, float, float, float]] = []
    with path.open(encoding="utf-8", errors="replace") as f:
        for k, line in enumerate(f, start=1):
            if not line.strip():
                continue
            where = f"{path}:{k}"
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as exc:
                raise TrackError(f"{where}: record: not JSON ({exc.msg})") from None
            if not isinstance(rec, dict) or not ({"scene", "track"} & set(rec)):
                raise TrackError(f"{where}: record: expected a 'scene' or 'track' object")
            if "scene" in rec:
                scene = rec["scene"]
                if rate is None and isinstance(scene, dict) and "fps" in scene:
                    rate = _number(scene["fps"], where, "scene.fps")
                    if rate <= 0:
                        raise TrackError(f"{where}: scene.fps: must be positive, got {rate:g}")
                continue
            tr = rec["track"]
            if not isinstance(tr, dict):
                raise TrackError(f"{where}: track: expected an object with f, p, x, y")
            for fld in ("f", "p", "x", "y"):
                if fld not in tr:
                    raise TrackError(f"{where}: track.{fld}: missing")
            frames.append((str(tr["p"]), *(_number(tr[c], where, f"track.{c}") for c in ("f", "x", "y"))))
            _check_size(len(frames), path)
    rate = 2.5 if rate is None else rate
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise TrackError(f"{path}: fps: must be a positive number, got {fps!r}")
    rows = [(tid, frame / rate, x, y) for tid, frame, x, y in frames]
    return _group(rows, path)


def read_tracks(path: str | Path, fmt: TrackFormat | str, fps: float | None = None) -> list[Track]:
    """Read ``path`` in format ``fmt``; ``fps`` is the frame rate of frame-numbered formats.

    Raises:
        TrackError: a malformed file (file, line and field named); OSError: an unreadable one.
    """
    try:
        fmt = TrackFormat(fmt)
    except ValueError:
        raise TrackError(f"unknown track format {fmt!r}; valid: {', '.join(f.value for f in TrackFormat)}") from None
    if fmt is TrackFormat.CSV:
        return read_csv(path)
    if fmt is TrackFormat.ETH:
        return read_eth(path, 25.0 if fps is None else fps)
    return read_trajnet(path, fps)
