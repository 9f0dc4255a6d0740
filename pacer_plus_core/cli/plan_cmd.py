"""``pacer-plus plan``: plan a full-body reference along a path, optionally with content."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from pacer_plus_core.cli.args import number
from pacer_plus_core.trajectory import SPEED_RANGE


def _parse_path(text: str):
    import numpy as np

    try:
        pts = [[float(v) for v in p.split(",")] for p in text.replace(" ", "").split(";") if p]
        arr = np.array(pts, dtype=float)
    except ValueError:
        raise ValueError(f"--path must look like '0,0;8,0;8,6', got {text!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"--path must look like '0,0;8,0;8,6', got {text!r}")
    return arr


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    p = sub.add_parser("plan", help="plan a kinematic full-body reference along a 2-D path",
                       description="Motion matching over the shipped locomotion along a path, with optional "
                       "masked content (a gesture, a library clip, a motion file or a text prompt).")  # fmt: skip
    p.add_argument("--path", required=True, help='waypoints "x,y;x,y;..." in metres')
    p.add_argument("--speed", type=number(0.0, 10.0, lo_open=True), default=1.3,
                   help=f"walking speed in m/s (clamped to {SPEED_RANGE[0]}-{SPEED_RANGE[1]}; default 1.3)")
    p.add_argument("--content", help="text prompt, library clip name, or motion file (.bvh/.txt/.npz)")
    p.add_argument("--parts", help="body-part preset for the content (default: from the prompt or clip)")
    p.add_argument("--content-start", type=number(0.0, 3600.0), default=1.0, help="content start time in s (default 1)")
    p.add_argument("--path-smoothing", type=number(0.0, 5.0), default=None, metavar="S",
                   help="follow the path averaged over +-S seconds, so corners, stops and pace changes take "
                   "2S seconds at a bounded acceleration (default 0.9, PlannerConfig.path_smoothing; 0: the path "
                   "exactly as given, corners in one instant)")
    p.add_argument("--out", type=Path, help="save the reference (pacer_plus .npz)")
    p.add_argument("--png", type=Path, help="render a strip of frames to this PNG")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=run)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Plan and report."""
    from pacer_plus_core import conventions as cv
    from pacer_plus_core.motion.io import resolve_content
    from pacer_plus_core.motion.library import save_library
    from pacer_plus_core.planner import PlannerConfig, evaluate_plan, plan
    from pacer_plus_core.planner.database import default_database
    from pacer_plus_core.trajectory import Trajectory

    traj = Trajectory.from_waypoints(_parse_path(args.path), speed=args.speed)
    clip, part = (None, None) if not args.content else resolve_content(args.content)
    if args.parts:
        part = cv.BodyPart(args.parts) if args.parts in {p.value for p in cv.BodyPart} else None
        if part is None:
            raise ValueError(f"unknown --parts {args.parts!r}; valid: {', '.join(p.value for p in cv.BodyPart)}")
    config = PlannerConfig()
    if args.path_smoothing is not None:
        config = dataclasses.replace(config, path_smoothing=args.path_smoothing)
    db = default_database()
    t0 = time.perf_counter()
    result = plan(traj, content=clip, part=part, content_start=traj.times[0] + args.content_start, config=config,
                  database=db)  # fmt: skip
    ms = 1000.0 * (time.perf_counter() - t0) / result.reference.num_frames
    report = {k: round(v, 4) if isinstance(v, float) else v for k, v in evaluate_plan(result, db).items()}
    shown = result.content_mask.any(0)
    report.update(ms_per_frame=round(ms, 4), duration_s=round(result.reference.duration, 3),
                  content=clip.name if clip is not None else None,
                  content_joints=[n for n, m in zip(cv.BODY_NAMES, shown, strict=True) if m])  # fmt: skip
    if args.out:
        report["out"] = str(save_library([result.reference], args.out))
    if args.png:
        import numpy as np

        from pacer_plus_core.rendering import render_clip, save_png

        n = result.reference.num_frames
        frames = np.linspace(0, n - 1, 8).astype(int).tolist()
        report["png"] = str(save_png(render_clip(result.reference, frames, azimuth=90, distance=3.0, lookat_z=1.0),
                                     args.png))  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(", ".join(f"{k}={v}" for k, v in report.items() if k != "content_joints"))
    return 0
