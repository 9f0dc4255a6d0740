"""``pacer-plus humanoid``: build a pedestrian body, write MJCF / URDF, print a summary."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pacer_plus_core.cli.args import number
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.humanoid.body import HEIGHT_RANGE_M, MASS_RANGE_KG, BodyParams


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``humanoid`` subcommand."""
    defaults = BodyParams()
    p = sub.add_parser(
        "humanoid",
        help="build a parametric pedestrian body (MJCF for MuJoCo, URDF for ROS tools)",
        description="Design a pedestrian body from stature, mass and sex (de Leva 1996 segment masses, "
        "SMPL mean-shape proportions) and write it as MJCF and/or URDF.",
    )
    p.add_argument("--height", type=number(0.0, lo_open=True), default=defaults.height,
                   help=f"stature in m, {HEIGHT_RANGE_M[0]}-{HEIGHT_RANGE_M[1]} (default {defaults.height})")
    p.add_argument("--mass", type=number(0.0, lo_open=True), default=defaults.mass,
                   help=f"mass in kg, {MASS_RANGE_KG[0]:g}-{MASS_RANGE_KG[1]:g} (default {defaults.mass:g})")
    p.add_argument("--sex", default=defaults.sex.value, help="male or female (default male)")
    p.add_argument("--mjcf", type=Path, help="write the MuJoCo model here")
    p.add_argument("--urdf", type=Path, help="write the URDF here")
    p.add_argument("--png", type=Path, help="render the rest pose to this PNG")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=run)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Build the body and write what was asked for."""
    body = build_humanoid(args.height, args.mass, args.sex)
    summary = body.summary()
    if args.mjcf:
        args.mjcf.parent.mkdir(parents=True, exist_ok=True)
        args.mjcf.write_text(body.mjcf)
        summary["mjcf"] = str(args.mjcf)
    if args.urdf:
        args.urdf.parent.mkdir(parents=True, exist_ok=True)
        args.urdf.write_text(body.urdf())
        summary["urdf"] = str(args.urdf)
    if args.png:
        summary["png"] = str(_render(body, args.png))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{summary['sex']} body: stature {summary['stature_m']} m, mass {summary['total_mass_kg']} kg, "
            f"pelvis {summary['pelvis_height_m']} m, {summary['bodies']} bodies, {summary['dof']} actuated DoF"
        )
        for key in ("mjcf", "urdf", "png"):
            if key in summary:
                print(f"  wrote {summary[key]}")
    return 0


def _render(body, path: Path) -> Path:
    import mujoco
    import numpy as np

    from pacer_plus_core.rendering import render_frame, save_png

    model = body.model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    centre = (0.0, 0.0, 0.5 * body.spec.stature)
    views = [render_frame(model, data, lookat=centre, azimuth=a, elevation=-5.0, distance=3.2) for a in (180, 120)]
    return save_png(np.concatenate(views, axis=1), path)
