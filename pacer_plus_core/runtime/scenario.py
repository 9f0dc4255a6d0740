"""Scenario files (YAML): terrain, duration and pedestrians, validated before anything is simulated.

```yaml
name: crossing            # optional
duration: 20              # simulated seconds
seed: 0
terrain: {kind: curb, seed: 0, size: 20} # or just: curb; size: side in m (of each tile for mixed)
camera: {mode: follow, target: crosser}  # or {mode: fixed, lookat: [0, 0, 0.8], distance: 12, ...}
pedestrians:
  - id: crosser
    body: {height: 1.75, mass: 72, sex: male}
    path: [[0, -6], [0, 6]]             # waypoints (m), map frame
    speed: 1.3                          # m/s: one value or one per segment; or times: [...]
    content: wave with the right hand   # a text prompt, a library clip name or a motion file
    content_start: 1.0                  # seconds along the path (default 0.5)
    parts: right_arm                    # a body-part preset or a list of body / joint names
    start: 0.0                          # seconds
    end: 12.0                           # optional: leaves the scene then (s; default: stays)
    mode: physics                       # or kinematic
```

``load_scenario`` collects every problem (unknown field, wrong type, NaN, bad path, unknown prompt,
missing motion file, unknown body part or joint) and raises one ``ScenarioError`` naming the file,
the field and the reason of each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid.body import BodyParams, Sex
from pacer_plus_core.motion.io import resolve_content
from pacer_plus_core.runtime.simulation import Mode
from pacer_plus_core.terrain import TerrainKind
from pacer_plus_core.trajectory import Trajectory

EXAMPLES = Path(__file__).parent / "scenarios"
"""The shipped example scenarios."""


class ScenarioError(ValueError):
    """Every problem found in a scenario file, one per line."""


@dataclass(frozen=True)
class PedestrianEntry:
    """One pedestrian of a scenario (validated)."""

    pid: str
    trajectory: Trajectory
    body: BodyParams = field(default_factory=BodyParams)
    content: str | None = None
    parts: str | tuple[str, ...] | None = None
    start: float = 0.0
    mode: Mode = Mode.PHYSICS
    content_start: float | None = None
    end: float | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario."""

    name: str
    path: Path | None
    duration: float
    seed: int
    terrain: TerrainKind
    terrain_seed: int
    pedestrians: tuple[PedestrianEntry, ...]
    camera: dict = field(default_factory=dict)
    terrain_size: float = 20.0


_TOP = {"name", "duration", "seed", "terrain", "camera", "pedestrians"}
_PED = {"id", "body", "path", "speed", "times", "content", "content_start", "parts", "start", "end", "mode"}
_BODY = {"height", "mass", "sex"}
_CAMERA = {"mode", "target", "lookat", "distance", "azimuth", "elevation"}


class _Checker:
    def __init__(self, where: str) -> None:
        self.where = where
        self.errors: list[str] = []

    def error(self, fld: str, reason: str) -> None:
        # one line per problem, whatever the file holds (a key or value with a line break)
        line = f"{self.where}: {fld}: {reason}"
        self.errors.append("".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in line))

    def unknown(self, mapping: dict, allowed: set[str], prefix: str) -> None:
        for k in mapping:
            if k not in allowed:
                self.error(f"{prefix}{k}", f"unknown field (valid: {', '.join(sorted(allowed))})")
                continue

    def number(self, value, fld: str, lo: float = -math.inf, hi: float = math.inf) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.error(fld, f"expected a number, got {value!r}")
            return None
        if not math.isfinite(value):
            self.error(fld, f"must be finite, got {value}")
            return None
        if not lo <= value <= hi:
            self.error(fld, f"must be within {lo:g}-{hi:g}, got {value}")
            return None
        return float(value)


def _points(c: _Checker, value, fld: str) -> np.ndarray | None:
    if not isinstance(value, list) or not value:
        c.error(fld, "expected a non-empty list of [x, y] waypoints")
        return None
    pts = []
    for i, p in enumerate(value):
        if not (isinstance(p, list) and len(p) == 2):
            c.error(f"{fld}[{i}]", f"expected [x, y], got {p!r}")
            return None
        x, y = c.number(p[0], f"{fld}[{i}][0]"), c.number(p[1], f"{fld}[{i}][1]")
        if x is None or y is None:
            return None
        pts.append((x, y))
    return np.array(pts)


def _content(c: _Checker, value, fld: str, base: Path | None) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        c.error(fld, f"expected a text prompt, clip name or motion file, got {value!r}")
        return None

    spec = value
    if Path(value).suffix.lower() in (".bvh", ".txt", ".json", ".npz") and base is not None:
        spec = str((base / value) if not Path(value).is_absolute() else Path(value))
        if not Path(spec).is_file():
            c.error(fld, f"motion file {spec} does not exist")
            return None
    try:
        resolve_content(spec)
    except (ValueError, OSError) as exc:
        c.error(fld, str(exc))
        return None
    return spec


def _parts(c: _Checker, value, fld: str) -> str | tuple[str, ...] | None:
    if value is None:
        return None
    if isinstance(value, str):
        try:
            cv.body_part_mask(value)
        except ValueError as exc:
            c.error(fld, str(exc))
            return None
        return value
    if isinstance(value, list) and all(isinstance(v, str) for v in value) and value:
        try:
            cv.bodies_from_names(value)
        except ValueError as exc:
            c.error(fld, str(exc))
            return None
        return tuple(value)
    c.error(fld, f"expected a body-part preset or a list of body/joint names, got {value!r}")
    return None


def _pedestrian(c: _Checker, doc, i: int, base: Path | None) -> PedestrianEntry | None:
    pre = f"pedestrians[{i}]."
    if not isinstance(doc, dict):
        c.error(f"pedestrians[{i}]", "expected a mapping")
        return None
    c.unknown(doc, _PED, pre)
    pid = doc.get("id", str(i))
    if not isinstance(pid, str | int) or not str(pid) or any(ch in str(pid) for ch in " /"):
        c.error(pre + "id", f"expected a name without spaces or '/', got {pid!r}")
    pid = str(pid)
    body = BodyParams()
    if "body" in doc:
        b = doc["body"]
        if not isinstance(b, dict):
            c.error(pre + "body", "expected a mapping with height, mass, sex")
        else:
            c.unknown(b, _BODY, pre + "body.")
            try:
                body = BodyParams(height=b.get("height", body.height), mass=b.get("mass", body.mass),
                                  sex=Sex(b.get("sex", body.sex)))  # fmt: skip
            except ValueError as exc:
                c.error(pre + "body", str(exc))
    traj = None
    if "path" not in doc:
        c.error(pre + "path", "missing (a list of [x, y] waypoints)")
    else:
        pts = _points(c, doc["path"], pre + "path")
        speed = doc.get("speed", 1.3)
        times = doc.get("times")
        if pts is not None:
            try:
                if times is not None:
                    traj = Trajectory.from_waypoints(pts, times=times)
                else:
                    speeds = speed if isinstance(speed, list) else [speed]
                    for k, s in enumerate(speeds):
                        c.number(s, pre + ("speed" if not isinstance(speed, list) else f"speed[{k}]"), 0.0, 1e3)
                    traj = Trajectory.from_waypoints(pts, speed=speed)
            except (ValueError, TypeError) as exc:
                c.error(pre + ("times" if times is not None else "path"), str(exc))
    content = _content(c, doc.get("content"), pre + "content", base)
    parts = _parts(c, doc.get("parts"), pre + "parts")
    start = c.number(doc.get("start", 0.0), pre + "start", 0.0, 1e6)
    end = None
    if "end" in doc:
        end = c.number(doc["end"], pre + "end", 0.0, 1e6)
        if end is not None and start is not None and end <= start:
            c.error(pre + "end", f"must be after start ({start:g} s), got {end:g}")
    content_start = None
    if "content_start" in doc:
        content_start = c.number(doc["content_start"], pre + "content_start", 0.0, 1e6)
    try:
        mode = Mode(doc.get("mode", "physics"))
    except ValueError:
        c.error(pre + "mode", f"expected physics or kinematic, got {doc.get('mode')!r}")
        mode = Mode.PHYSICS
    if traj is None or start is None:
        return None
    return PedestrianEntry(pid, traj, body, content, parts, start, mode, content_start, end)


def parse_scenario(doc, where: str = "<scenario>", base: Path | None = None) -> Scenario:
    """Validate a scenario mapping (see the module docstring); raises ``ScenarioError``."""
    c = _Checker(where)
    if not isinstance(doc, dict):
        raise ScenarioError(f"{where}: expected a mapping at the top level")
    c.unknown(doc, _TOP, "")
    duration = c.number(doc.get("duration", 20.0), "duration", 1.0 / cv.CONTROL_HZ, 3600.0)
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        c.error("seed", f"expected an integer, got {seed!r}")
        seed = 0
    terrain = doc.get("terrain", "flat")
    t_kind, t_seed, t_size = terrain, 0, 20.0
    if isinstance(terrain, dict):
        c.unknown(terrain, {"kind", "seed", "size"}, "terrain.")
        t_kind, t_seed = terrain.get("kind", "flat"), terrain.get("seed", 0)
        t_size = c.number(terrain.get("size", 20.0), "terrain.size", 2.0, 2000.0) or 20.0
    try:
        kind = TerrainKind(t_kind)
    except ValueError:
        c.error("terrain", f"unknown terrain {t_kind!r} (valid: {', '.join(k.value for k in TerrainKind)})")
        kind = TerrainKind.FLAT
    camera = doc.get("camera", {}) or {}
    if not isinstance(camera, dict):
        c.error("camera", "expected a mapping")
        camera = {}
    c.unknown(camera, _CAMERA, "camera.")
    peds_doc = doc.get("pedestrians")
    peds: list[PedestrianEntry] = []
    if not isinstance(peds_doc, list) or not peds_doc:
        c.error("pedestrians", "expected a non-empty list")
    else:
        for i, p in enumerate(peds_doc):
            entry = _pedestrian(c, p, i, base)
            if entry is not None:
                peds.append(entry)
        ids = [p.pid for p in peds]
        for dup in sorted({x for x in ids if ids.count(x) > 1}):
            c.error("pedestrians", f"id {dup!r} used more than once")
    if camera.get("mode") == "follow" and camera.get("target") not in [p.pid for p in peds] + [None]:
        c.error("camera.target", f"no pedestrian {camera.get('target')!r}")
    if c.errors:
        raise ScenarioError("\n".join(c.errors))
    return Scenario(str(doc.get("name", Path(where).stem)), Path(where) if base else None, float(duration),
                    int(seed), kind, int(t_seed), tuple(peds), dict(camera), float(t_size))  # fmt: skip


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (a path, or the name of a shipped example)."""
    p = Path(path)
    if not p.is_file() and (EXAMPLES / f"{path}.yaml").is_file():
        p = EXAMPLES / f"{path}.yaml"
    if not p.is_file():
        shipped = ", ".join(sorted(f.stem for f in EXAMPLES.glob("*.yaml")))
        raise ScenarioError(f"{path}: no such scenario file (shipped examples: {shipped})")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{p}: not valid YAML ({exc})") from None
    return parse_scenario(doc, str(p), p.parent)


def random_street(pedestrians: int = 6, seconds: float = 12.0, seed: int = 0) -> Scenario:
    """The demo's street (seeded).

    A curb terrain (road for y < 0, one sidewalk 10-20 cm up for y > 0). Sidewalk walkers go both
    ways along it, each path long enough to keep walking for the whole run; every third pedestrian
    walks along the road and then crosses, stepping up the curb onto the sidewalk; each shows a
    gesture.
    """
    if not (1 <= pedestrians <= 1000) or not (0 < seconds <= 3600):
        raise ScenarioError("pedestrians must be 1-1000 and seconds 0-3600")
    rng = np.random.default_rng(seed)
    gestures = ["wave_right", "phone_call_left", "texting", "look_around", "point_right", "carry_bag_right"]
    peds = []
    for i in range(pedestrians):
        speed = float(rng.uniform(0.8, 1.5))
        way = 1.0 if i % 2 else -1.0  # both directions
        length = min(speed * seconds + 1.0, 16.0)  # walking to the end of the run (the terrain is 20 m)
        if i % 3:  # sidewalk walkers
            y = rng.uniform(1.5, 8.0)
            x0 = -way * length / 2 + rng.uniform(-0.5, 0.5)
            pts = [[x0, y], [x0 + way * length, y + rng.uniform(-0.5, 0.5)]]
        else:  # crossers: along the road, then up the curb onto the sidewalk
            y, x0 = rng.uniform(-6.0, -2.0), -way * rng.uniform(4.0, 7.0)
            turn = x0 + way * rng.uniform(2.0, 4.0)
            pts = [[x0, y], [turn, y], [turn + way * 1.0, rng.uniform(3.0, 7.0)]]
        traj = Trajectory.from_waypoints(np.array(pts), speed=speed)
        body = BodyParams(height=float(rng.uniform(1.55, 1.90)), mass=float(rng.uniform(50, 90)),
                          sex=Sex.FEMALE if i % 2 else Sex.MALE)  # fmt: skip
        peds.append(PedestrianEntry(str(i), traj, body, gestures[i % len(gestures)],
                                    content_start=float(rng.uniform(0.5, 3.0))))  # fmt: skip
    camera = {"mode": "fixed", "lookat": [0.0, 1.0, 0.6], "distance": 9.0, "azimuth": 120.0, "elevation": -25.0}
    return Scenario("demo", None, float(seconds), seed, TerrainKind.CURB, seed, tuple(peds), camera)
