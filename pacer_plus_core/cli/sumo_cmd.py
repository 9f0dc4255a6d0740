"""``pacer-plus sumo``: co-simulate with SUMO (libsumo): traffic from SUMO, pedestrian bodies from pacer_plus."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from pacer_plus_core.cli.args import ASSIST, BOOST_HELP, SEED, integer, number


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sumo`` subcommand."""
    p = sub.add_parser("sumo", help="co-simulate with SUMO traffic (libsumo)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--net", type=Path, help="an existing SUMO network (.net.xml); random trips are generated on it")
    src.add_argument("--town", choices=["grid", "zebra"], default="grid",
                     help="generate a town: a 4x4 grid with traffic lights (default) or with unsignalised "
                     "zebra crossings")  # fmt: skip
    p.add_argument("--duration", type=number(0.0, 3600.0, lo_open=True), default=60.0,
                   help="simulated seconds (default 60)")
    p.add_argument("--physics-radius", type=number(0.0, 10000.0), default=30.0,
                   help="SUMO pedestrians this close to the focus become physics pedestrians (m)")  # fmt: skip
    p.add_argument("--max-physics", type=integer(0, 1000), default=10,
                   help="at most this many physics pedestrians (default 10)")
    p.add_argument("--kinematic-radius", type=number(0.0, 10000.0), default=60.0,
                   help="SUMO pedestrians this close become full-body kinematic pedestrians (m; 0: none)")  # fmt: skip
    p.add_argument("--wave-at-stopped-cars", action="store_true",
                   help="content rule: pacer_plus pedestrians wave (right arm) at a car that stops within 12 m")
    p.add_argument("--cars", type=integer(0, 100000), default=50,
                   help="cars departing in the first seconds (default 50)")
    p.add_argument("--pedestrians", type=integer(0, 100000), default=50, help="SUMO pedestrians (default 50)")
    p.add_argument("--focus", help="x,y of the focus (default: the junction nearest the network's centre)")
    p.add_argument("--focus-vehicle", metavar="ID",
                   help="the focus follows this SUMO vehicle (an ego car, e.g. veh0) while it drives")
    p.add_argument("--no-driver-layer", action="store_true",
                   help="leave braking to SUMO alone (by default cars also brake for pacer_plus bodies in their path)")
    p.add_argument("--policy", default="default", help="policy file, 'default' or 'none' (kinematic bodies)")
    p.add_argument("--assist", type=ASSIST, metavar="SCALE",
                   help="run the policy with this virtual-assistant scale (0-1: a capped pelvis wrench toward the "
                   "reference, reported as assist_force; 0 = unassisted physics; default: the policy file's)")
    p.add_argument("--assist-boost", type=ASSIST, metavar="SCALE", help=BOOST_HELP)
    p.add_argument("--seed", type=SEED, default=42, help="trip and SUMO seed (default 42)")
    p.add_argument("--out", type=Path, default=Path("out/sumo"), help="output directory (default out/sumo)")
    p.add_argument("--video", type=Path, help="render the pacer_plus pedestrians to a video (.mp4 or .gif)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the JSON summary")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Generate or take the scenario, co-simulate, summarise."""
    from pacer_plus_core.runtime.session import resolve_policy
    from pacer_plus_core.sumo.config import BridgeConfig, ContentRule, parse_focus
    from pacer_plus_core.sumo.cosim import run_cosim
    from pacer_plus_core.sumo.network import SumoError
    from pacer_plus_core.sumo.town import make_town, write_scenario

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(levelname)s: %(message)s")
    focus = parse_focus(args.focus, "--focus")
    scenario = args.out / "scenario"
    try:
        if args.net is not None:
            cfg = write_scenario(args.net, scenario, args.cars, args.pedestrians, args.seed)
        else:
            cfg = make_town(scenario, cars=args.cars, pedestrians=args.pedestrians, seed=args.seed,
                            zebra=args.town == "zebra")  # fmt: skip
        policy = resolve_policy(args.policy, args.assist, args.assist_boost)
        if policy is None:
            print("pacer-plus sumo: no policy loaded: pacer_plus pedestrians are KINEMATIC", file=sys.stderr)
        bcfg = BridgeConfig(cfg, args.physics_radius, args.max_physics, kinematic_radius=args.kinematic_radius,
                            focus=focus, focus_vehicle=args.focus_vehicle, seed=args.seed,
                            yield_to_bodies=not args.no_driver_layer,
                            content_rules=(ContentRule(),) if args.wave_at_stopped_cars else ())  # fmt: skip
        summary = run_cosim(bcfg, args.duration, args.out, policy=policy, progress=not args.no_progress,
                            video=args.video)  # fmt: skip
    except (SumoError, RuntimeError) as exc:
        raise ValueError(str(exc)) from None
    print(json.dumps(summary, indent=2) if args.json else
          f"{summary['sumo_agents']} SUMO agents, {summary['physics_pedestrians']} physics and "
          f"{summary['kinematic_pedestrians']} kinematic pedestrians at most, "
          f"{summary['handovers']} handovers, {summary['errors']} errors, x{summary['realtime_factor']} realtime; "
          f"bag {summary['bag']}")  # fmt: skip
    for e in summary["error_messages"]:
        print(f"error: {e}", file=sys.stderr)
    return 1 if summary["errors"] else (130 if summary["interrupted"] else 0)
