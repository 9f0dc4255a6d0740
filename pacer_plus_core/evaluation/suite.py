"""Evaluation suites: cases as YAML (the shipped ``standard`` and ``street``), checked field by field."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from pacer_plus_core import conventions as cv
from pacer_plus_core.terrain import TerrainKind

PARTS = ("whole", "upper", "left_arm", "right_arm")


class SuiteError(ValueError):
    """A malformed suite file (the message names the file, case and field)."""


@dataclass(frozen=True)
class Case:
    """One evaluation case (see the module docstring)."""

    name: str
    terrain: str = "flat"
    terrain_seed: int = 0
    waypoints: tuple[tuple[float, float], ...] | None = None
    speed: float = 1.3
    trajectory_seed: int | None = None
    content: str | None = None
    part: str = "whole"
    joints: tuple[str, ...] | None = None
    start: float = 1.0
    duration: float = 20.0
    confidence_seed: int | None = None
    body: dict = field(default_factory=dict)


def _case_from(doc: dict, where: str) -> Case:
    names = {f.name for f in dataclasses.fields(Case)}
    unknown = sorted(set(doc) - names)
    if unknown:
        raise SuiteError(f"{where}: unknown fields {', '.join(unknown)}; valid: {', '.join(sorted(names))}")
    if "name" not in doc:
        raise SuiteError(f"{where}: every case needs a name")
    d = dict(doc)
    if not isinstance(d["name"], str) or not d["name"]:
        raise SuiteError(f"{where}: name must be a non-empty string")
    for key in ("terrain", "part", "content"):
        if key in d and d[key] is not None and not isinstance(d[key], str):
            raise SuiteError(f"{where}: {key} must be a string, got {d[key]!r}")
    for key, lo, hi in (("speed", 0.05, 3.0), ("start", 0.0, 3600.0), ("duration", 0.5, 3600.0)):
        if key in d:
            v = d[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                raise SuiteError(f"{where}: {key} must be a number within {lo:g}-{hi:g}, got {v!r}")
    for key in ("terrain_seed", "trajectory_seed", "confidence_seed"):
        if d.get(key) is not None and (isinstance(d[key], bool) or not isinstance(d[key], int) or d[key] < 0):
            raise SuiteError(f"{where}: {key} must be a non-negative integer, got {d[key]!r}")
    if "body" in d and not isinstance(d["body"], dict):
        raise SuiteError(f"{where}: body must be a mapping")
    if d.get("waypoints") is not None:
        try:
            d["waypoints"] = tuple((float(x), float(y)) for x, y in d["waypoints"])
        except (TypeError, ValueError):
            raise SuiteError(f"{where}: waypoints must be a list of [x, y] pairs") from None
    if d.get("joints") is not None:
        try:
            d["joints"] = tuple(str(j) for j in d["joints"])
            cv.bodies_from_names(d["joints"])
        except (TypeError, ValueError) as exc:
            raise SuiteError(f"{where}: joints: {exc}") from None
    if d.get("terrain", "flat") not in {k.value for k in TerrainKind}:
        raise SuiteError(f"{where}: terrain must be one of {', '.join(k.value for k in TerrainKind)}")
    if d.get("part", "whole") not in {p.value for p in cv.BodyPart} | {"confidence"}:
        raise SuiteError(f"{where}: part must be a body-part preset or 'confidence'")
    return Case(**d)


SUITES = ("standard", "street")
"""Shipped suites: ``standard`` (the issue's table) and ``street`` (single corners of 45-180° at
0.6-1.4 m/s, stopping after a walk, standing; flat ground)."""


def load_suite(name_or_path: str) -> list[Case]:
    """A shipped suite (``SUITES``) or a YAML file with a ``cases:`` list."""
    if name_or_path in SUITES:
        ref = resources.files("pacer_plus_core.evaluation") / f"{name_or_path}.yaml"
        text, where = ref.read_text(), f"{name_or_path} suite"
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise SuiteError(f"{path}: no such suite file")
        text, where = path.read_text(), str(path)
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise SuiteError(f"{where}: not valid YAML ({exc})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("cases"), list) or not doc["cases"]:
        raise SuiteError(f"{where}: expected a non-empty 'cases:' list")
    cases = []
    for i, c in enumerate(doc["cases"]):
        try:
            cases.append(_case_from(c, f"{where}, case {i} ({c.get('name', '?') if isinstance(c, dict) else c})"))
        except ValueError as exc:
            raise SuiteError(str(exc)) from None
    return cases
