"""Running a scenario end to end: simulate, record the bag, render the video, summarise.

Used by ``pacer-plus run`` and ``pacer-plus demo``. Ctrl-C (SIGINT) stops the loop after the
current frame (the signal is held until the frame is written) and the bag is closed properly; the
summary says ``interrupted``.
"""

from __future__ import annotations

import logging
import shutil
import signal
import time
from collections.abc import Callable
from pathlib import Path

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.policy import SHIPPED_POLICY, Policy, check_assist
from pacer_plus_core.recording import BagRecorder
from pacer_plus_core.runtime.scenario import Scenario
from pacer_plus_core.runtime.simulation import Mode, Simulation
from pacer_plus_core.terrain import make_terrain

log = logging.getLogger("pacer_plus.runtime")

DEFAULT_POLICY = SHIPPED_POLICY
"""The shipped policy (``policy.SHIPPED_POLICY``)."""


def default_policy():
    """The shipped ``Policy``, or None (with a logged warning) while none ships."""
    if DEFAULT_POLICY.is_file():
        return Policy(DEFAULT_POLICY)
    log.warning("no shipped policy at %s", DEFAULT_POLICY)
    return None


def resolve_policy(spec: str | None, assist: float | None = None, boost: float | None = None):
    """``None``/``"default"``: the shipped policy; ``"none"``: kinematic only; else a policy file path.

    Args:
        assist: run the policy with this virtual-assistant scale (0-1: a capped pelvis wrench toward
            the reference, reported per pedestrian as ``assist_force``; 0 = unassisted physics)
            instead of the one in its file; None keeps the file's.
        boost: the assist's scale for a body about to fall (``EnvConfig.assist_boost``; 0: none)
            instead of the file's; None keeps the file's.

    Raises:
        ValueError: an assist outside 0-1 (``PolicyError``, a ValueError, for an unreadable file).
    """
    if assist is not None:
        assist = check_assist(assist)
    if spec in (None, "default"):
        policy = default_policy()
    elif spec == "none":
        policy = None
    else:
        policy = Policy(spec)
    if policy is not None and assist is not None:
        policy.assist = assist
    if policy is not None and boost is not None:
        policy.assist_gains["assist_boost"] = check_assist(boost, "assist boost")
    return policy


def run_session(scenario: Scenario, policy, out: Path, video: Path | None = None, seconds: float | None = None,
                progress: bool = True, video_fps: int | None = None,
                observer: Callable[[float, list], None] | None = None, processes: int = 1) -> dict:  # fmt: skip
    """Simulate ``scenario`` with ``policy`` into ``out/bag`` (replaced), optionally render ``video``.

    ``processes`` > 1: the pedestrians are split over that many runtime processes
    (``shards.ShardedSimulation``, one physics thread each); the bag and the summary are the same kind.

    Returns the summary: ``pedestrians``, ``sim_seconds``, ``wall_seconds``, ``realtime_factor``
    (simulated over wall seconds of simulation and recording, rendering excluded), ``falls``, ``bag``,
    ``video``, per-stage seconds, modes, warnings, ``interrupted``, and the assist disclosed over
    every physics pedestrian-frame (``Simulation.assist_figures``: ``assist`` scale,
    ``assist_force_n`` mean, ``assist_force_p95_n``, ``assist_force_peak_n``, ``assist_force_bw``,
    ``assist_duty``, ``assist_releases``). ``observer(time, states)`` is called after every frame
    (e.g. to score the replayed paths).
    """
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag_path = out / "bag"
    if bag_path.exists():
        shutil.rmtree(bag_path)
    duration = float(seconds if seconds is not None else scenario.duration)
    terrain = make_terrain(scenario.terrain, seed=scenario.terrain_seed, size=scenario.terrain_size)
    if processes > 1:
        from pacer_plus_core.runtime.shards import ShardedSimulation

        sim = ShardedSimulation(terrain, policy=policy, processes=processes, seed=scenario.seed)
    else:
        sim = Simulation(terrain, policy=policy, seed=scenario.seed)
    t0 = time.perf_counter()
    sim.add_many([{"pid": p.pid, "trajectory": p.trajectory, "body": p.body, "content": p.content, "parts": p.parts,
                   "start_time": p.start, "mode": p.mode, "content_start": p.content_start}
                  for p in scenario.pedestrians])  # fmt: skip
    urdfs: dict = {}
    announced: set[str] = set()
    frames = round(duration * cv.CONTROL_HZ)
    gif = video is not None and Path(video).suffix.lower() == ".gif"
    video_fps = video_fps or (10 if gif else 15)  # GIFs are large: fewer, smaller frames
    every = max(1, round(cv.CONTROL_HZ / video_fps))
    video_frames: list = []
    follow: list = []
    target = scenario.camera.get("target") if scenario.camera.get("mode") == "follow" else None
    t_record = 0.0
    interrupted = False
    rec = BagRecorder(bag_path)
    rec.add_static(0.0)
    leaving = {p.pid: p.end for p in scenario.pedestrians if p.end is not None}
    gone: dict = {}  # pedestrians that left the scene: (their record, their mode)
    done = 0
    stop = []  # SIGINT ends the run after the current frame, so the bag never holds half a frame
    try:
        old_handler = signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    except ValueError:  # not the main thread: Ctrl-C stays a KeyboardInterrupt
        old_handler = None
    try:
        for k in tqdm(range(frames), desc="simulate", unit="frame", disable=not progress):
            if stop:
                raise KeyboardInterrupt
            for pid in [pid for pid, end in leaving.items() if end <= sim.time + 1e-9]:
                gone[pid] = (sim.pedestrians[pid], sim.mode_of(pid))
                sim.remove(pid)  # leaves the scene (its ``end``)
                del leaving[pid]
            sim.step()
            states = sim.states()
            a = time.perf_counter()
            for pid in states.pids:
                if pid not in announced:
                    announced.add(pid)
                    body = sim.pedestrians[pid].body
                    if body not in urdfs:
                        urdfs[body] = build_humanoid(body.height, body.mass, body.sex).urdf()
                    traj = sim.pedestrians[pid].trajectory
                    rec.add_pedestrian(pid, sim.time, urdfs[body], traj.points,
                                       terrain.height_at(traj.points))  # fmt: skip
            rec.write_frame(sim.time, states)
            done = k + 1  # this frame is in the bag
            t_record += time.perf_counter() - a
            if observer is not None:
                observer(sim.time, states)
            if video is not None and k % every == 0:
                video_frames.append([(sim.model_of(s.pid), s.qpos) for s in states])
                tgt = next((s.pos[0] for s in states if s.pid == target), None)
                follow.append(tgt)
    except KeyboardInterrupt:
        interrupted = True
        log.warning("interrupted at t=%.2f s; closing the bag", sim.time)
    except OSError as exc:  # a full disk, a vanished directory: say so, keep what was written
        raise OSError(f"bag {bag_path}: {exc.strerror or exc} while recording at t={sim.time:.2f} s; the frames "
                      f"before are in the bag (pacer-plus bag repair {bag_path} OUT recovers them)") from None
    finally:
        if old_handler is not None:
            signal.signal(signal.SIGINT, old_handler)
        try:
            rec.close()
        except OSError as exc:  # the disk is still full: the chunks already written stay readable
            log.warning("bag %s not closed cleanly (%s)", bag_path, exc)
        sim.close()
    wall = time.perf_counter() - t0
    sim_s = done / cv.CONTROL_HZ
    render_s = 0.0
    if video is not None and video_frames and not interrupted:
        a = time.perf_counter()
        from pacer_plus_core.rendering import render_pedestrian_video

        scene = sim.model_of(scenario.pedestrians[0].pid)
        fixed = None if target else scenario.camera
        render_pedestrian_video(video_frames, scene, video, fps=cv.CONTROL_HZ / every, camera=fixed,
                                follow=follow if target else None, progress=progress,
                                size=(360, 640) if gif else (540, 960))  # fmt: skip
        render_s = time.perf_counter() - a
    every_mode = {pid: m for pid, (_, m) in gone.items()} | {pid: sim.mode_of(pid) for pid in sim.pedestrians}
    states = {pid: p for pid, (p, _) in gone.items()} | dict(sim.pedestrians)
    modes = {m.value: sum(1 for v in every_mode.values() if v is m) for m in Mode}
    warnings = sorted({w for p in states.values() for w in p.warnings})
    if policy is None and any(p.mode is Mode.PHYSICS for p in scenario.pedestrians):
        warnings.insert(0, "no policy: physics pedestrians ran KINEMATIC (planner playback, no physics)")
    return {
        "scenario": scenario.name, "pedestrians": len(scenario.pedestrians), "processes": processes,
        "sim_seconds": round(sim_s, 3),
        "wall_seconds": round(wall, 2), "realtime_factor": round(sim_s / max(wall, 1e-9), 3),
        "falls": int(sum(p.falls for p in states.values())), "bag": str(bag_path),
        "video": str(video) if video is not None and render_s else None, "messages": int(sum(rec.counts.values())),
        "modes": modes, "policy": getattr(policy, "path", None) and str(policy.path),
        **sim.assist_figures(),
        "stage_seconds": {**{k: round(v, 3) for k, v in sim.timing.items()}, "recording": round(t_record, 3),
                          "rendering": round(render_s, 3)},
        "warnings": warnings, "interrupted": interrupted,
    }  # fmt: skip
