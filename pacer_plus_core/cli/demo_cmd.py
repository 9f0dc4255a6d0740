"""``pacer-plus demo``: a street of animated pedestrians recorded to an MCAP bag, plus a GIF."""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

PHYSICS_NOTE = ("physics mode needs a trained policy and none ships yet (training/LOG.md): every pedestrian "
                "is KINEMATIC (planner playback, no physics)")  # fmt: skip


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser("demo", help="animate a street of pedestrians, record an MCAP bag and a GIF")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory (default out/demo)")
    p.add_argument("--video", type=Path, help="GIF file (default OUT/demo.gif)")
    p.add_argument("--pedestrians", type=int, default=6, help="number of pedestrians (default 6)")
    p.add_argument("--seconds", type=float, default=12.0, help="simulated seconds (default 12)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the JSON summary")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Plan, record and render."""
    import numpy as np

    from pacer_plus_core import conventions as cv
    from pacer_plus_core.humanoid import build_humanoid
    from pacer_plus_core.motion.gestures import gesture_clips
    from pacer_plus_core.recording import BagRecorder
    from pacer_plus_core.runtime import KinematicCrowd
    from pacer_plus_core.terrain import make_terrain
    from pacer_plus_core.trajectory import Trajectory

    if not (1 <= args.pedestrians <= 200) or not (0 < args.seconds <= 600):
        raise ValueError("--pedestrians must be 1-200 and --seconds 0-600")
    print(f"pacer-plus demo: {PHYSICS_NOTE}", file=sys.stderr)
    t0 = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    terrain = make_terrain("curb", seed=args.seed)  # road (y < 0) with a curb up to the sidewalk
    crowd = KinematicCrowd(height_fn=terrain)
    gestures = ["wave_right", "phone_call_left", "texting", "look_around", "point_right", "carry_bag_right"]
    clips = gesture_clips()
    for i in range(args.pedestrians):
        y = rng.uniform(1.0, 8.0) if i % 3 else rng.uniform(-7.0, -1.0)
        x0 = rng.uniform(-8.0, -2.0)
        pts = [[x0, y], [x0 + rng.uniform(4, 8), y + rng.uniform(-0.5, 0.5)]]
        if i % 3 == 0:  # crossers: from the road up the curb onto the sidewalk
            pts.append([pts[-1][0] + 1.0, rng.uniform(3.0, 7.0)])
        traj = Trajectory.from_waypoints(np.array(pts), speed=float(rng.uniform(0.8, 1.5)))
        content = clips[gestures[i % len(gestures)]]
        crowd.add(str(i), traj, content=content, content_start=float(rng.uniform(0.5, 3.0)), duration=args.seconds)
    plan_s = time.perf_counter() - t0

    args.out.mkdir(parents=True, exist_ok=True)
    bag_path = args.out / "bag"
    shutil.rmtree(bag_path, ignore_errors=True)
    body = build_humanoid()
    rec = BagRecorder(bag_path)
    frames = round(args.seconds * cv.CONTROL_HZ)
    try:
        for pid, p in crowd.pedestrians.items():
            rec.add_pedestrian(pid, 0.0, body.urdf(), p.result.trajectory.points)
        for k in range(frames):
            rec.write_frame(k / cv.CONTROL_HZ, crowd.state(k / cv.CONTROL_HZ))
    finally:
        rec.close()
    record_s = time.perf_counter() - t0 - plan_s
    video = args.video or args.out / "demo.gif"
    t_render = time.perf_counter()
    _render_gif(crowd, terrain, video, args.seconds)
    render_s = time.perf_counter() - t_render
    wall = time.perf_counter() - t0
    summary = {"pedestrians": args.pedestrians, "sim_seconds": args.seconds, "wall_seconds": round(wall, 2),
               "realtime_factor": round(args.seconds / (plan_s + record_s), 2), "falls": 0, "mode": "kinematic",
               "bag": str(bag_path), "video": str(video), "messages": sum(rec.counts.values()),
               "plan_seconds": round(plan_s, 2), "record_seconds": round(record_s, 2),
               "render_seconds": round(render_s, 2),
               "note": PHYSICS_NOTE}  # fmt: skip
    print(json.dumps(summary, indent=2) if args.json else
          f"{args.pedestrians} kinematic pedestrians, {args.seconds:g} s: bag {bag_path}, video {video}")  # fmt: skip
    return 0


def _render_gif(crowd, terrain, path: Path, seconds: float, fps: int = 10) -> None:
    import mujoco
    from PIL import Image

    from pacer_plus_core import conventions as cv
    from pacer_plus_core.env.scene import scene_model
    from pacer_plus_core.humanoid import design_body
    from pacer_plus_core.humanoid.body import BodyParams
    from pacer_plus_core.rendering import draw_many

    model = scene_model(design_body(BodyParams()), terrain)
    model.vis.quality.shadowsize = 0  # software GL: shadows cost most of the frame time
    datas = {pid: mujoco.MjData(model) for pid in crowd.pedestrians}
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.0, 1.0, 0.6)
    cam.distance, cam.azimuth, cam.elevation = 12.0, 120.0, -28.0
    images = []
    with mujoco.Renderer(model, 270, 480, max_geom=20000) as renderer:
        for k in range(0, int(seconds * cv.CONTROL_HZ), cv.CONTROL_HZ // fps):
            for p in crowd.pedestrians.values():
                j = min(k, len(p.hinge) - 1)
                d = datas[p.pid]
                d.qpos[:3] = p.result.reference.root_pos[j]
                d.qpos[3:7] = p.result.reference.local_rot[j, 0]
                d.qpos[7:] = p.hinge[j]
                mujoco.mj_kinematics(model, d)
                mujoco.mj_camlight(model, d)  # lights follow the bodies' frames
            images.append(Image.fromarray(draw_many(renderer, model, list(datas.values()), cam)))
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
