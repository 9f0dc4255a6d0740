"""``pacer-plus sumo``: the co-simulation loop, recorded to a bag (and optionally a video)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.recording import BagRecorder
from pacer_plus_core.sumo.bridge import BridgeConfig, SumoBridge
from pacer_plus_core.sumo.markers import agent_markers_cdr, agent_shapes
from pacer_plus_core.sumo.network import SumoError


def run_cosim(cfg: BridgeConfig, duration: float, out: Path, policy=None, progress: bool = False,
              video: Path | None = None) -> dict:  # fmt: skip
    """Run the co-simulation for ``duration`` s, recording to ``out/bag``; returns the summary.

    The bag has the pedestrians (as ``pacer-plus run``) plus ``/sumo/markers`` (cars as boxes, SUMO
    pedestrians as cylinders) at 30 Hz. Any SUMO failure ends the run with the bag closed.
    """
    import shutil

    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag_path = out / "bag"
    if bag_path.exists():
        shutil.rmtree(bag_path)
    rec = BagRecorder(bag_path)
    rec.add_static(0.0)
    announced: set[str] = set()
    urdfs: dict = {}
    bridge = None
    t0 = time.perf_counter()
    frames = round(duration * cv.CONTROL_HZ)
    done = 0
    interrupted = False
    video_frames: list = []
    follow: list = []  # the camera follows the pacer_plus pedestrian nearest the focus
    shapes: list = []  # SUMO cars and pedestrians near the camera
    try:
        bridge = SumoBridge(cfg, policy=policy, recorder=rec)
        for k in tqdm(range(frames), desc="co-simulate", unit="frame", disable=not progress):
            bridge.step()
            if not bridge.running:
                break
            t = bridge.sim.time
            states = bridge.sim.states()
            for pid in states.pids:  # each taken-over pedestrian's body and path, once, as run's bag has them
                if pid not in announced:
                    announced.add(pid)
                    ped = bridge.sim.pedestrians[pid]
                    if ped.body not in urdfs:
                        urdfs[ped.body] = build_humanoid(ped.body.height, ped.body.mass, ped.body.sex).urdf()
                    pts = ped.trajectory.points
                    rec.add_pedestrian(pid, t, urdfs[ped.body], pts, bridge.sim.terrain.height_at(pts))
            rec.write_frame(t, states)
            rec.write_raw("/sumo/markers", "visualization_msgs/msg/MarkerArray", t, agent_markers_cdr(bridge, t))
            done = k + 1
            if video is not None and k % 3 == 0:
                video_frames.append([(bridge.sim.model_of(s.pid), s.qpos) for s in states])
                near = min(states, key=lambda s: np.linalg.norm(s.pos[0, :2] - bridge.focus), default=None)
                follow.append(None if near is None else near.pos[0])
                shapes.append(agent_shapes(bridge, bridge.focus if near is None else near.pos[0, :2]))
    except KeyboardInterrupt:
        interrupted = True
    except SumoError as exc:  # the finally below closes the bag before the caller sees this
        raise SumoError(f"{exc} (bag {bag_path} closed)") from None
    finally:
        rec.close()
        if bridge is not None:
            bridge.close()
    wall = time.perf_counter() - t0
    if video is not None and any(video_frames):
        from pacer_plus_core.rendering import render_pedestrian_video

        scene = scene_model(design_body(BodyParams()), bridge.sim.terrain)
        cam = {"lookat": [*bridge.focus, 0.8], "distance": 7.0, "elevation": -20.0}
        render_pedestrian_video(video_frames, scene, video, fps=10, camera=cam, follow=follow, progress=progress,
                                extras=shapes)  # fmt: skip
    st = bridge.stats
    errs = st.position_errors
    return {"sumo_agents": st.max_agents, "physics_pedestrians": st.max_physics,
            "kinematic_pedestrians": st.max_kinematic, "mode_switches": st.mode_switches,
            "content_events": st.content_events, "handovers": st.handovers_out,
            "handovers_in": st.handovers_in, "clean_handovers": st.clean_handovers_out,
            "contacts": bridge.sim.vehicle_contacts,
            "falls": bridge.sim.falls,
            **bridge.sim.assist_figures(),
            "sumo_collisions": st.collisions, "errors": len(st.errors), "error_messages": st.errors,
            "sim_seconds": round(done / cv.CONTROL_HZ, 2), "wall_seconds": round(wall, 2),
            "realtime_factor": round(done / cv.CONTROL_HZ / max(wall, 1e-9), 3),
            "position_error_max_m": round(max(errs), 4) if errs else None, "bag": str(bag_path),
            "video": str(video) if video is not None and any(video_frames) else None,
            "interrupted": interrupted}  # fmt: skip
