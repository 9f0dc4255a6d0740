"""``pacer-plus demo`` and ``pacer-plus run``: pedestrians simulated, recorded to an MCAP bag, rendered."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from pacer_plus_core.cli.args import ASSIST, BOOST_HELP, SEED, integer, number


def _common(p: argparse.ArgumentParser, out_default: str) -> None:
    p.add_argument("--out", type=Path, default=Path(out_default), help=f"output directory (default {out_default})")
    p.add_argument("--video", type=Path, help="render a video (.mp4 or .gif)")
    p.add_argument("--policy", default="default",
                   help="policy file, 'default' (the shipped one) or 'none' (kinematic only)")  # fmt: skip
    p.add_argument("--assist", type=ASSIST, metavar="SCALE",
                   help="run the policy with this virtual-assistant scale (0-1: a capped pelvis wrench toward the "
                   "reference, reported as assist_force; 0 = unassisted physics; default: the policy file's)")
    p.add_argument("--assist-boost", type=ASSIST, metavar="SCALE", help=BOOST_HELP)
    p.add_argument("--processes", type=integer(1, 256), default=1,
                   help="split the pedestrians over this many runtime processes, one physics thread each "
                   "(default 1: one process, physics in threads); the bag is the same")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the JSON summary")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` and ``run`` subcommands."""
    p = sub.add_parser("demo", help="animate a street of pedestrians, record an MCAP bag and a video")
    _common(p, "out/demo")
    p.add_argument("--pedestrians", type=integer(1, 200), default=6, help="number of pedestrians (default 6)")
    p.add_argument("--seconds", type=number(0.0, 600.0, lo_open=True), default=12.0,
                   help="simulated seconds (default 12)")
    p.add_argument("--seed", type=SEED, default=0, help="random seed (default 0)")
    p.set_defaults(run=run_demo)
    r = sub.add_parser("run", help="run a scenario file (YAML) and record it")
    r.add_argument("scenario", help="scenario YAML file, or a shipped example: crossing, sidewalk_crowd, wave_at_car")
    _common(r, "out/run")
    r.add_argument("--seconds", type=number(0.0, 3600.0, lo_open=True), help="override the scenario's duration")
    r.set_defaults(run=run_scenario)


def _report(summary: dict, as_json: bool) -> int:
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{summary['pedestrians']} pedestrians ({summary['modes']['physics']} physics, "
              f"{summary['modes']['kinematic']} kinematic), {summary['sim_seconds']:g} s simulated in "
              f"{summary['wall_seconds']:g} s (x{summary['realtime_factor']:g} realtime), {summary['falls']} falls; "
              f"bag {summary['bag']}" + (f", video {summary['video']}" if summary["video"] else ""))  # fmt: skip
    for w in summary["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    return 130 if summary["interrupted"] else 0


def _session(scenario, args, seconds=None) -> dict:
    from pacer_plus_core.runtime.session import resolve_policy, run_session

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(levelname)s: %(message)s")
    policy = resolve_policy(args.policy, args.assist, args.assist_boost)
    if policy is None:
        print("pacer-plus: no policy loaded: every pedestrian is KINEMATIC (planner playback, no physics)",
              file=sys.stderr)  # fmt: skip
    return run_session(scenario, policy, args.out, video=args.video, seconds=seconds, progress=not args.no_progress,
                       processes=args.processes)


def run_demo(args: argparse.Namespace) -> int:
    """Random street → bag (+ video, default ``OUT/demo.gif``)."""
    from pacer_plus_core.runtime.scenario import random_street

    args.video = args.video or args.out / "demo.gif"
    return _report(_session(random_street(args.pedestrians, args.seconds, args.seed), args), args.json)


def run_scenario(args: argparse.Namespace) -> int:
    """Scenario file → bag (+ video)."""
    from pacer_plus_core.runtime.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    return _report(_session(scenario, args, args.seconds), args.json)
