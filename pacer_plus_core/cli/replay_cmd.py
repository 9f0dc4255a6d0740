"""``pacer-plus replay``: a logged 2-D track file replayed as full-body pedestrians into a bag."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from pacer_plus_core.cli.args import ASSIST, BOOST_HELP, integer, number


def _floats(text: str, n: int, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"{name}: expected {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n:
        raise ValueError(f"{name}: expected {n} comma-separated numbers, got {text!r}")
    return values


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``replay`` subcommand."""
    p = sub.add_parser("replay", help="replay logged 2-D pedestrian tracks as full-body pedestrians",
                       description="Read a track log (csv: header naming t,id,x,y[,heading]; eth: ETH/BIWI "
                       "obsmat.txt; trajnet: TrajNet++ .ndjson), smooth it keeping real stops, bridge short gaps "
                       "and split at long ones, clamp speeds to a walking body's, and animate every person "
                       "(their path and body in the bag, as pacer-plus run writes it).")  # fmt: skip
    p.add_argument("tracks", type=Path, help="the track file")
    p.add_argument("--format", dest="fmt", choices=("csv", "eth", "trajnet"), default="csv",
                   help="track file format (default csv)")
    p.add_argument("--fps", type=number(0.0, 1000.0, lo_open=True),
                   help="frame rate of frame-numbered formats (eth default 25, trajnet: the "
                   "scene's, else 2.5)")  # fmt: skip
    p.add_argument("--window", help="A,B: replay only log seconds A to B")
    p.add_argument("--max", dest="max_tracks", type=integer(1), help="replay at most N tracks (the earliest)")
    p.add_argument("--transform", default="0,0,0,1",
                   help="x,y,yaw,scale from the log's frame into the map: scale, rotate by yaw (rad), then offset "
                   "(default 0,0,0,1)")  # fmt: skip
    p.add_argument("--terrain", default="flat", help="terrain family under the scene (default flat)")
    p.add_argument("--mode", choices=("physics", "kinematic"), default="kinematic",
                   help="physics: the policy in MuJoCo with its assist; kinematic: the planner (default)")
    p.add_argument("--policy", default=None, help="policy file for physics mode (default: the shipped one)")
    p.add_argument("--assist", type=ASSIST, metavar="SCALE",
                   help="run the policy with this assist scale (0-1; default: the policy file's)")
    p.add_argument("--assist-boost", type=ASSIST, metavar="SCALE", help=BOOST_HELP)
    p.add_argument("--scenario-out", type=Path, help="also write the equivalent scenario YAML here")
    p.add_argument("--video", type=Path, help="render a video (.mp4 or .gif)")
    p.add_argument("--out", type=Path, default=Path("out/replay"), help="output directory (default out/replay)")
    p.add_argument("--processes", type=integer(1, 256), default=1,
                   help="split the pedestrians over this many runtime processes (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Read, convert, replay, report."""
    import yaml

    from pacer_plus_core.runtime.session import resolve_policy
    from pacer_plus_core.tracks import TrackConfig, read_tracks, to_trajectories
    from pacer_plus_core.tracks.replay import replay, scenario_document

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(levelname)s: %(message)s")
    window = _floats(args.window, 2, "--window") if args.window else None
    cfg = TrackConfig(transform=_floats(args.transform, 4, "--transform"), window=window,  # type: ignore[arg-type]
                      max_tracks=args.max_tracks)  # fmt: skip
    tracks = read_tracks(args.tracks, args.fmt, args.fps)
    paths, warnings = to_trajectories(tracks, cfg)
    policy = resolve_policy(args.policy, args.assist, args.assist_boost) if args.mode == "physics" else None
    if args.mode == "physics" and policy is None:
        warnings.append("no policy: physics pedestrians ran KINEMATIC (planner playback, no physics)")
    n_tracks = len({p.tid for p in paths})
    summary, scenario, _ = replay(paths, args.out, tracks=n_tracks, terrain=args.terrain, mode=args.mode,
                                  policy=policy, video=args.video, progress=not args.no_progress,
                                  warnings=warnings, processes=args.processes)  # fmt: skip
    if args.scenario_out:
        args.scenario_out.parent.mkdir(parents=True, exist_ok=True)
        args.scenario_out.write_text(yaml.safe_dump(scenario_document(scenario), sort_keys=False))
        summary["scenario_file"] = str(args.scenario_out)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        err = summary["path_error_mean_m"]
        print(f"{summary['tracks']} tracks -> {summary['pedestrians']} pedestrians, {summary['sim_seconds']:g} s "
              f"(x{summary['realtime_factor']:g} realtime), path error mean {err if err is None else f'{err:.3f}'} m, "
              f"{summary['falls']} falls; bag {summary['bag']}")  # fmt: skip
    for w in summary["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    return 130 if summary["interrupted"] else 0
