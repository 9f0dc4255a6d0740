"""A track log replayed as full-body pedestrians: scenario, run, and how closely the bodies followed.

``replay_scenario`` turns ``ReplayPath`` objects into a ``Scenario`` (each person appears at its
first observation and leaves after its last), ``scenario_document`` writes the same scenario as
YAML-ready data so that a replay can be edited and re-run with ``pacer-plus run``, and ``replay``
runs it through ``runtime.session.run_session`` (the bag is ``run``'s) while scoring every pelvis
against the path it was given.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.runtime.scenario import PedestrianEntry, Scenario
from pacer_plus_core.runtime.session import run_session
from pacer_plus_core.runtime.simulation import Mode
from pacer_plus_core.terrain import TerrainKind
from pacer_plus_core.tracks.convert import ReplayPath

LINGER_S = 0.5
"""A replayed person stays this long after its last observation before it leaves the scene."""
TERRAIN_MARGIN = 5.0
"""Metres of terrain around the farthest replayed point (beyond its border there is no ground)."""


def replay_scenario(paths: list[ReplayPath], terrain: TerrainKind | str = TerrainKind.FLAT,
                    mode: Mode | str = Mode.KINEMATIC, name: str = "replay") -> Scenario:  # fmt: skip
    """The scenario that replays ``paths``.

    The terrain is centred on the map origin and large enough for every path; the camera looks at
    the middle of where people walk from far enough to see them all.
    """
    extent = max(float(np.abs(p.trajectory.points).max()) for p in paths)
    pts = np.concatenate([p.trajectory.points for p in paths])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, span = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    ends = [p.start + float(p.trajectory.times[-1]) for p in paths]
    peds = tuple(PedestrianEntry(p.pid, p.trajectory, start=p.start, mode=Mode(mode), end=end + LINGER_S)
                 for p, end in zip(paths, ends, strict=True))  # fmt: skip
    duration = min(max(ends) + LINGER_S, 3600.0)
    return Scenario(name, None, duration, 0, TerrainKind(terrain), 0, peds,
                    {"mode": "fixed", "lookat": [float(centre[0]), float(centre[1]), 0.8],
                     "distance": max(5.0, 0.55 * span), "elevation": -30.0},
                    terrain_size=2.0 * (extent + TERRAIN_MARGIN))  # fmt: skip


def scenario_document(scenario: Scenario) -> dict:
    """``scenario`` as a scenario-file mapping (``runtime.scenario``), numbers rounded to the millimetre."""

    def r(values):
        return np.round(np.asarray(values, dtype=np.float64), 3).tolist()

    peds = []
    for p in scenario.pedestrians:
        entry = {"id": p.pid, "path": r(p.trajectory.points), "times": r(p.trajectory.times),
                 "start": round(p.start, 3), "mode": p.mode.value}  # fmt: skip
        if p.end is not None:
            entry["end"] = round(p.end, 3)
        peds.append(entry)
    return {"name": scenario.name, "duration": round(scenario.duration, 3), "seed": scenario.seed,
            "terrain": {"kind": scenario.terrain.value, "seed": scenario.terrain_seed,
                        "size": round(scenario.terrain_size, 3)},
            "camera": scenario.camera, "pedestrians": peds}  # fmt: skip


class PathScore:
    """Pelvis-to-path distances of every replayed pedestrian, frame by frame (``run_session``'s observer)."""

    def __init__(self, scenario: Scenario) -> None:
        self.entries = {p.pid: p for p in scenario.pedestrians}
        self.seen: dict[str, tuple[list[float], list[np.ndarray]]] = {pid: ([], []) for pid in self.entries}

    def __call__(self, t: float, states: list) -> None:
        """Keep one frame's pelvis positions (scored in one batch per pedestrian by ``figures``)."""
        for s in states:
            e = self.seen.get(s.pid)
            if e is not None:
                e[0].append(t - self.entries[s.pid].start)
                e[1].append(s.pos[0, :2])

    @property
    def errors(self) -> dict[str, np.ndarray]:
        """Per pedestrian: the pelvis's distance to where its path is, in every frame within the path's time."""
        out = {}
        for pid, (taus, xy) in self.seen.items():
            tau, e = np.asarray(taus), self.entries[pid]
            inside = (tau >= 0.0) & (tau <= float(e.trajectory.times[-1]))
            if inside.any():
                target = e.trajectory.position(tau[inside])
                out[pid] = np.linalg.norm(np.asarray(xy)[inside] - target, axis=1)
        return out

    def figures(self) -> dict[str, float | None]:
        """``path_error_mean_m`` (mean over pedestrians of each one's mean) and ``path_error_max_m``."""
        per = [v for v in self.errors.values() if len(v)]
        if not per:
            return {"path_error_mean_m": None, "path_error_max_m": None}
        return {"path_error_mean_m": round(float(np.mean([v.mean() for v in per])), 4),
                "path_error_max_m": round(float(max(v.max() for v in per)), 4)}  # fmt: skip


def replay(paths: list[ReplayPath], out: Path, *, tracks: int, terrain: TerrainKind | str = TerrainKind.FLAT,
           mode: Mode | str = Mode.KINEMATIC, policy=None, video: Path | None = None, progress: bool = False,
           warnings: list[str] | None = None, processes: int = 1) -> tuple[dict, Scenario, PathScore]:  # fmt: skip
    """Run the replay of ``paths`` into ``out/bag``; the summary, the scenario and the per-frame scores.

    Summary keys: ``tracks``, ``pedestrians``, ``path_error_mean_m``, ``path_error_max_m``,
    ``falls``, ``sim_seconds``, ``realtime_factor``, ``bag``, ``warnings``, plus ``run``'s others
    (modes, the assist's figures, stage seconds, video). ``processes``: ``run_session``'s.
    """
    scenario = replay_scenario(paths, terrain, mode)
    score = PathScore(scenario)
    summary = run_session(scenario, policy, out, video=video, progress=progress, observer=score, processes=processes)
    summary = {"tracks": tracks, **summary, **score.figures(),
               "warnings": sorted(set(warnings or []) | set(summary["warnings"])),
               "standing": sum(p.standing for p in paths),
               "frames_per_s": cv.CONTROL_HZ}  # fmt: skip
    return summary, scenario, score
