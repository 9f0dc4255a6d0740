"""Co-simulation settings (``BridgeConfig``, ``ContentRule``) and their parsing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class ContentRule:
    """Content a pacer_plus pedestrian shows when something happens around it.

    ``when="vehicle_stopped"``: a car within ``distance`` m has stopped (speed < 0.3 m/s) — e.g.
    wave at the car that stopped for you. The content plays once per ``cooldown`` seconds.
    """

    content: str = "wave_right"
    parts: str | None = "right_arm"
    when: str = "vehicle_stopped"
    distance: float = 12.0
    cooldown: float = 15.0


@dataclass(frozen=True)
class BridgeConfig:
    """Co-simulation settings.

    Attributes:
        sumocfg: the SUMO configuration (network + routes).
        physics_radius: SUMO pedestrians within this distance of the focus become physics pedestrians (m).
        max_physics: at most this many at a time.
        kinematic_radius: SUMO pedestrians within this distance (beyond ``physics_radius``, or over
            ``max_physics``) become full-body kinematic pedestrians driven by pacer_plus (0: none).
        lookahead: metres of the route ahead that become a physics pedestrian's trajectory.
        focus: world xy of the focus (default: the junction nearest the network's centre).
        focus_vehicle: a SUMO vehicle id the focus follows while it drives (an ego car); the fixed
            ``focus`` is used before it departs and after it arrives.
        seed: SUMO's random seed.
        content_rules: ``ContentRule`` s applied to every pedestrian pacer_plus drives.
        vehicle_slots: the nearest cars put as kinematic boxes into each physics pedestrian's world
            (contacts are simulated and counted).
        scene: ``network`` (sidewalks raised by a curb, roads and crossings at road level, from the
            network's lanes: ``sumo.scene``) or ``flat``.
        yield_to_bodies: a driver layer on top of SUMO's: a car with a pacer_plus body in its path
            (ahead within its braking distance + 6 m, within half its width + 1 m of its heading
            line) is slowed to stop 2 m short of it (``vehicle.setSpeed``; released when clear).
            SUMO 1.28 alone does not stop for an external person on an unsignalised zebra crossing.
    """

    sumocfg: Path
    physics_radius: float = 30.0
    max_physics: int = 10
    kinematic_radius: float = 0.0
    lookahead: float = 40.0
    focus: tuple[float, float] | None = None
    focus_vehicle: str | None = None
    seed: int = 0
    scene: str = "network"
    vehicle_slots: int = 4
    content_rules: tuple[ContentRule, ...] = ()
    yield_to_bodies: bool = True


def parse_focus(text: str | None, name: str = "focus") -> tuple[float, float] | None:
    """``"x,y"`` → ``(x, y)``; empty or None → None (the default focus).

    Raises:
        ValueError: naming ``name`` for anything else.
    """
    if text is None or not str(text).strip():
        return None
    try:
        x, y = (float(v) for v in str(text).split(","))
    except ValueError:
        raise ValueError(f"{name} must be x,y, got {text!r}") from None
    return x, y
