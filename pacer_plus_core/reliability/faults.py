"""Faults and long runs: SIGKILL while recording, a full disk, a path flood, churn, a soak."""


from __future__ import annotations

import gc
import io
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.cli import main
from pacer_plus_core.recording import BagRecorder
from pacer_plus_core.recording.bag import repair
from pacer_plus_core.runtime import Simulation
from pacer_plus_core.runtime.session import default_policy
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import SamplerConfig, Trajectory, next_path, sample_trajectory_on


def _rss_mb() -> float:
    """Resident memory of this process (MB), from ``/proc`` (the peak where it is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


_RECORDER_CHILD = """
import sys, numpy as np
from pacer_plus_core.recording import BagRecorder
from pacer_plus_core.runtime import Simulation
from pacer_plus_core.trajectory import Trajectory
sim = Simulation("flat", policy=None, threads=1)
for i in range(5):
    sim.add(f"p{i}", Trajectory.from_waypoints(np.array([[0.0, i], [30.0, i]]), speed=1.2), mode="kinematic")
rec = BagRecorder(sys.argv[1])
rec.add_static(0.0)
while True:
    sim.step()
    rec.write_frame(sim.time, sim.states())
    print(f"{sim.time:.4f}", flush=True)
"""


def bag_kill(trials: int, seed: int = 0) -> dict:
    """SIGKILL a recording child at random moments; repair each bag and open it with both readers."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    rng = np.random.default_rng(seed)
    repaired, lost = 0, []
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(trials):
            bag = Path(tmp) / f"bag{k}"
            proc = subprocess.Popen([sys.executable, "-c", _RECORDER_CHILD, str(bag)], stdout=subprocess.PIPE,
                                    stderr=subprocess.DEVNULL, text=True, env=env)  # fmt: skip
            reached = [0.0]
            reader = threading.Thread(target=lambda p=proc, r=reached: [r.__setitem__(0, float(ln)) for ln in p.stdout],
                                      daemon=True)  # fmt: skip
            reader.start()
            deadline = time.monotonic() + 60.0
            while reached[0] == 0.0 and time.monotonic() < deadline:  # the child is up and writing
                time.sleep(0.05)
            time.sleep(float(rng.uniform(0.2, 3.0)))
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
            reader.join(timeout=5)
            try:
                out = repair(bag, Path(tmp) / f"fixed{k}")
                with AnyReader([out]) as r:
                    last = max((m[1] for m in r.messages()), default=0) / 1e9
                with open(next(out.glob("*.mcap")), "rb") as f:
                    n = sum(1 for _ in make_reader(f).iter_messages())
                if n > 0:
                    repaired += 1
                    lost.append(max(0.0, reached[0] - last))
            except Exception:  # a bag that does not repair or open counts as not repaired (``repaired``)
                pass
    # over the repaired bags (an unrepaired one has no frames to count; None when none repaired)
    return {"trials": trials, "repaired": repaired, "max_lost_s": round(max(lost), 3) if lost else None}


def disk_full() -> dict:
    """A recording onto a full 600 kB tmpfs: one clear error line, and the frames before it readable."""
    from contextlib import redirect_stderr

    from rosbags.highlevel import AnyReader

    with tempfile.TemporaryDirectory() as tmp:
        disk = Path(tmp) / "disk"
        disk.mkdir()
        mount = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=600k", "tmpfs", str(disk)], capture_output=True)
        if mount.returncode:
            return {"clear_error": None, "frames_readable": None, "note": "mounting a tmpfs needs root"}
        try:
            err = io.StringIO()
            with redirect_stderr(err):
                rc = main(["run", "crossing", "--policy", "none", "--out", str(disk / "out"), "--no-progress"])
            lines = [ln for ln in err.getvalue().splitlines() if ln.startswith("pacer-plus run: error:")]
            clear = rc == 2 and len(lines) == 1 and "No space left" in lines[0] and "Traceback" not in err.getvalue()
            out = repair(disk / "out" / "bag", Path(tmp) / "repaired")
            with AnyReader([out]) as reader:
                frames = sum(1 for c, *_ in reader.messages() if c.topic.endswith("/joint_states"))
            return {"clear_error": bool(clear), "frames_readable": int(frames)}  # joint-state messages
        finally:
            subprocess.run(["umount", "-l", str(disk)], check=False, capture_output=True)


def _walkers(n: int, seed: int):
    """``n`` kinematic walkers' paths: 4 m at 0.3-0.6 m/s from random points of a flat 20 m terrain's middle."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        a = rng.uniform(0, 2 * np.pi)
        start = rng.uniform(-4, 4, 2)
        end = start + 8.0 * np.array([np.cos(a), np.sin(a)]) * 0.5
        out.append((f"p{i}", Trajectory.from_waypoints(np.array([start, end]), speed=float(rng.uniform(0.3, 0.6)))))
    return out


def flood(pedestrians: int = 20, seconds: float = 10.0, rate_hz: float = 1000.0) -> dict:
    """A 30 Hz paced runtime while path requests arrive at ``rate_hz``: the frame rate it keeps, its memory."""
    sim = Simulation("flat", policy=None, threads=1)
    for pid, traj in _walkers(pedestrians, 1):
        sim.add(pid, traj, mode="kinematic")
    stop = threading.Event()
    sent = [0]

    def flooder():
        k, start = 0, time.perf_counter()
        while not stop.is_set():
            ahead = start + k / rate_hz - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)
            pid = f"p{k % pedestrians}"
            d = 1.0 + 0.1 * (k % 7)  # a changing path; every seventh request repeats one
            sim.request_path(pid, Trajectory.from_waypoints(np.array([[0.0, 0.0], [d * 4, 1.0]]), speed=1.2))
            sent[0] += 1
            k += 1

    th = threading.Thread(target=flooder, daemon=True)
    rss0 = _rss_mb()
    th.start()
    frames, t0, windows = 0, time.perf_counter(), []
    window_start, window_frames = t0, 0
    try:
        while time.perf_counter() - t0 < seconds:
            next_at = t0 + (frames + 1) * cv.CONTROL_DT
            sim.step()
            sim.states()
            frames += 1
            window_frames += 1
            now = time.perf_counter()
            if now - window_start >= 1.0:
                windows.append(window_frames / (now - window_start))
                window_start, window_frames = now, 0
            if next_at > now:
                time.sleep(next_at - now)
    finally:
        stop.set()
        th.join(timeout=5)
        sim.close()
    rss1 = _rss_mb()
    return {"requests": sent[0], "request_rate_hz": round(sent[0] / seconds, 1),
            "min_rate_hz": round(min(windows), 2) if windows else None,
            "rss_growth_pct": round(100.0 * (rss1 - rss0) / rss0, 2)}  # fmt: skip


def churn(cycles: int) -> dict:
    """``cycles`` add-step-remove cycles on a runtime; pedestrians, threads and file handles left over."""

    def fds() -> int:
        try:
            return len(os.listdir("/proc/self/fd"))
        except OSError:
            return 0

    gc.collect()
    threads0, fds0 = threading.active_count(), fds()
    sim = Simulation("flat", policy=None, threads=1)
    walkers = _walkers(8, 2)
    for k in range(cycles):
        _pid, traj = walkers[k % len(walkers)]
        sim.add(f"c{k}", traj, mode="kinematic")
        if k % 3 == 0:
            sim.request_path(f"c{k}", walkers[(k + 1) % len(walkers)][1])
        sim.step()
        sim.remove(f"c{k}")
    left = len(sim.pedestrians)
    sim.close()
    gc.collect()
    return {"cycles": cycles, "leaked_pedestrians": left, "leaked_threads": threading.active_count() - threads0,
            "leaked_fds": fds() - fds0}  # fmt: skip


def soak(minutes: float, pedestrians: int = 50, physics: bool = True, progress=None) -> dict:
    """``pedestrians`` walking with recording for ``minutes`` simulated minutes; memory every minute.

    ``progress(minute, rss_mb, realtime_factor, falls)`` is called after each simulated minute.
    """
    policy = default_policy() if physics else None
    terrain = make_terrain("curb", seed=0, size=40.0)
    sim = Simulation(terrain, policy=policy, threads=2)
    rng = np.random.default_rng(3)
    cfg = SamplerConfig(duration=40.0, speed_range=(0.8, 1.4), stop_rate=0.0)
    for i in range(pedestrians):
        sim.add(f"s{i}", sample_trajectory_on(rng, terrain, cfg), mode="physics" if policy else "kinematic")
    samples, rates = [], []
    frames_per_min = round(60 * cv.CONTROL_HZ)
    with tempfile.TemporaryDirectory() as tmp:
        rec = BagRecorder(Path(tmp) / "bag")
        rec.add_static(0.0)
        try:
            for _m in range(max(1, round(minutes))):
                t0 = time.perf_counter()
                for _ in range(frames_per_min):
                    sim.step()
                    rec.write_frame(sim.time, sim.states())
                    for p in list(sim.pedestrians.values()):  # a walk that ended gets a new one from where it is
                        if sim.arrived(p.pid):
                            sim.request_path(p.pid, next_path(rng, terrain, p.pos[0, :2], cfg))
                rates.append(60.0 / (time.perf_counter() - t0))
                samples.append(_rss_mb())
                if progress is not None:  # a long soak says how it goes, minute by minute
                    progress(len(samples), samples[-1], rates[-1], sim.falls)
        finally:
            rec.close()
            sim.close()
    k5 = min(4, len(samples) - 1)  # minute 5 (or the last minute of a shorter run)
    return {"minutes": len(samples), "pedestrians": pedestrians, "mode": "physics" if policy else "kinematic",
            "rss_mb": [round(v, 1) for v in samples],
            "rss_growth_pct": round(100.0 * (samples[-1] - samples[k5]) / samples[k5], 2),
            "realtime_factor": [round(r, 3) for r in rates],
            "rate_drop_pct": round(100.0 * (rates[k5] - rates[-1]) / rates[k5], 2),
            "falls": sim.falls, **sim.planner.lag_figures()}  # fmt: skip


