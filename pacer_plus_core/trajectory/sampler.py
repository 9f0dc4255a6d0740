"""Random pedestrian-like trajectories for training and evaluation (seeded).

Pedestrians walk at a preferred speed with small wanders, occasionally turn sharply (up to 180°),
change speed or stop for a while. Numbers follow the spirit of PACER+'s generator
(``amp/env/util/traj_generator.py``: per-step heading noise, rare sharp turns, speed drift) but at
pedestrian speeds, with explicit stops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core.trajectory.path import SPEED_RANGE, Trajectory


@dataclass(frozen=True)
class SamplerConfig:
    """Trajectory sampler settings.

    Attributes:
        duration: seconds of path.
        dt: spacing of the generated points (s).
        speed_range: preferred walking speeds drawn uniformly (m/s).
        heading_noise: std of the heading random walk (rad/s^0.5).
        sharp_turn_rate: sharp turns per second.
        max_turn: largest sharp turn (rad).
        speed_change_rate: speed changes per second.
        stop_rate: stops per second.
        stop_duration: stop length range (s).
    """

    duration: float = 20.0
    dt: float = 0.5
    speed_range: tuple[float, float] = (0.5, 1.8)
    heading_noise: float = 0.15
    sharp_turn_rate: float = 0.05
    max_turn: float = np.pi
    speed_change_rate: float = 0.1
    stop_rate: float = 0.02
    stop_duration: tuple[float, float] = (1.0, 3.0)


def sample_trajectory(rng: np.random.Generator, config: SamplerConfig = SamplerConfig(),
                      start: tuple[float, float] = (0.0, 0.0)) -> Trajectory:  # fmt: skip
    """One random trajectory starting at ``start`` with a random heading."""
    cfg = config
    n = int(np.ceil(cfg.duration / cfg.dt))
    heading = rng.uniform(-np.pi, np.pi)
    speed = rng.uniform(*cfg.speed_range)
    pos = np.array(start, dtype=np.float64)
    points, times = [pos.copy()], [0.0]
    t = 0.0
    for _ in range(n):
        if rng.random() < cfg.stop_rate * cfg.dt:
            t += rng.uniform(*cfg.stop_duration)
            points.append(pos.copy())
            times.append(t)
            continue
        if rng.random() < cfg.sharp_turn_rate * cfg.dt:
            heading += rng.uniform(-cfg.max_turn, cfg.max_turn)
        if rng.random() < cfg.speed_change_rate * cfg.dt:
            speed = rng.uniform(*cfg.speed_range)
        heading += rng.normal(scale=cfg.heading_noise * np.sqrt(cfg.dt))
        pos = pos + np.clip(speed, *SPEED_RANGE) * cfg.dt * np.array([np.cos(heading), np.sin(heading)])
        t += cfg.dt
        points.append(pos.copy())
        times.append(t)
    return Trajectory(np.array(times), np.array(points))


EDGE_MARGIN = 1.0
"""Metres a sampled path keeps from the border of the terrain (``sample_trajectory_on``)."""
PATH_TRIES = 200


def sample_trajectory_on(rng: np.random.Generator, terrain, config: SamplerConfig = SamplerConfig(),
                         margin: float = EDGE_MARGIN, tail: float = 1.0,
                         start: tuple[float, float] | None = None) -> Trajectory:  # fmt: skip
    """A random trajectory from a walkable point of ``terrain`` (or from ``start``) that stays on it.

    Draws start and path again until the path, and ``tail`` seconds past its end (planners run a
    little longer), keeps ``margin`` m inside the terrain's border.

    Args:
        terrain: a ``terrain.Terrain`` (``sample_walkable`` and ``contains``).

    Raises:
        ValueError: nothing fits in ``PATH_TRIES`` draws.
    """
    for _ in range(PATH_TRIES):
        at = terrain.sample_walkable(rng, 1)[0] if start is None else start
        traj = sample_trajectory(rng, config, start=(float(at[0]), float(at[1])))
        times = np.linspace(traj.times[0], traj.times[-1] + tail, 400)
        if terrain.contains(traj.position(times), margin).all():
            return traj
    size = " x ".join(f"{v:g}" for v in terrain.size)
    raise ValueError(f"no sampled path of {config.duration:g} s at up to {config.speed_range[1]:g} m/s stays on the "
                     f"{size} m terrain in {PATH_TRIES} draws; use a larger terrain or shorter paths")


def next_path(rng: np.random.Generator, terrain, start, config: SamplerConfig = SamplerConfig()) -> Trajectory:
    """A random path from ``start`` that stays on ``terrain``, else a straight walk back to its middle.

    For long runs that give each pedestrian a new path from wherever its last one ended: near a
    corner of a small terrain no random path of ``config.duration`` may fit.
    """
    try:
        return sample_trajectory_on(rng, terrain, config, start=(float(start[0]), float(start[1])))
    except ValueError:  # no random path from here stays on the terrain
        middle = np.asarray(terrain.origin, dtype=np.float64) + np.asarray(terrain.size, dtype=np.float64) / 2
        return Trajectory.from_waypoints(np.array([np.asarray(start, dtype=np.float64)[:2], middle]), speed=1.0)
