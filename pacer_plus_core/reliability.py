"""``pacer-plus bench reliability``: bad input, faults and long runs, measured.

Every part is sized by its caller (``inputs`` per channel, ``trials``, ``soak_minutes``) so that the
default test suite runs a small version and the ``slow`` tests and the README the full one.

* **channels**: seeded generated inputs (valid, boundary and hostile: mutated valid files, random
  bytes, NaN/inf, wrong shapes and types) through each parser: ROS messages through
  ``pacer_plus_ros.convert`` (``nav_msgs/Path``, ``trajectory_msgs/JointTrajectory``,
  ``PedestrianCommand``), scenario and suite YAML, motion files (BVH, DeepMimic text, SMPL
  ``.npz``), track logs (CSV, ETH, TrajNet++) and policy files. An input is *accepted* (and its
  value checked), *rejected* with the parser's error class and a message of one line per problem,
  each naming its field, a *crash* (any other exception, or a message that is not that), a *hang*
  (over ``HANG_S``) or a *silent accept* (accepted, but the value is invalid). The generator is
  numpy's, not hypothesis's, so the command runs in the product's environment;
  ``tests/test_fuzz.py`` drives the same parsers with hypothesis.
* **bag_kill**: a recording child process SIGKILLed at a random moment, its bag repaired
  (``recording.repair``) and opened with ``rosbags`` and the ``mcap`` reader; ``max_lost_s`` is the
  largest gap between the last frame the child reported written and the last frame in the repaired
  bag.
* **disk_full**: a recording onto a 600 kB tmpfs (needs root; None otherwise).
* **flood**: a runtime of kinematic pedestrians paced at 30 Hz while another thread requests new
  paths at 1 kHz (``Simulation.request_path``, what the node's path topic calls).
* **churn**: add/remove cycles; what is left over.
* **soak**: pedestrians with recording for ``soak_minutes`` simulated minutes; resident memory
  each simulated minute.
"""

from __future__ import annotations

import contextlib
import gc
import io
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml

HANG_S = 5.0
"""An input that takes longer than this to accept or reject counts as a hang."""

HOSTILE_FLOATS = (float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 0.0, -0.0, 1e-320)


def _rss_mb() -> float:
    """Resident memory of this process (MB), from ``/proc`` (the peak where it is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# -- channels -----------------------------------------------------------------------------------
def _value(rng: np.random.Generator):
    """A scalar that is sometimes fine and sometimes hostile."""
    k = rng.integers(6)
    if k == 0:
        return float(rng.choice(HOSTILE_FLOATS))
    if k == 1:
        return str(rng.choice(["", "abc", "nan", "1e400", "-1", "\x00", "é", "0x10"]))
    if k == 2:
        return int(rng.integers(-(10**6), 10**6))
    if k == 3:
        return None
    if k == 4:
        return [float(v) for v in rng.normal(0, 10, rng.integers(0, 4))]
    return float(rng.normal(0, 5))


def _mutate(blob: bytes, rng: np.random.Generator) -> bytes:
    """A valid file's bytes truncated, with bytes flipped, or spliced with garbage."""
    b = bytearray(blob)
    k = rng.integers(4)
    if k == 0 and b:
        return bytes(b[: rng.integers(len(b))])
    if k == 1 and b:
        for i in rng.integers(0, len(b), rng.integers(1, 8)):
            b[i] = int(rng.integers(256))
        return bytes(b)
    if k == 2:
        return bytes(rng.integers(0, 256, rng.integers(0, 600), dtype=np.uint8))
    at = int(rng.integers(len(b) + 1))
    return bytes(b[:at]) + bytes(rng.integers(0, 256, rng.integers(1, 64), dtype=np.uint8)) + bytes(b[at:])


class _Channel:
    """One input channel.

    ``make(rng)`` gives an input, ``parse(x)`` accepts it (returning the value) or raises ``errors``;
    ``valid(value)`` checks an accepted value.
    """

    def __init__(self, name: str, make: Callable, parse: Callable, errors: tuple, valid: Callable) -> None:
        self.name, self.make, self.parse, self.errors, self.valid = name, make, parse, errors, valid


def _finite_traj(t) -> bool:
    return bool(np.all(np.isfinite(t.points)) and np.all(np.isfinite(t.times)) and np.all(np.diff(t.times) > 0))


def _channels(work: Path) -> list[_Channel]:
    from pacer_plus_core.evaluation import SuiteError, load_suite
    from pacer_plus_core.motion.io import load_motion_file
    from pacer_plus_core.motion.library import MotionError
    from pacer_plus_core.policy import SHIPPED_POLICY, Policy, PolicyError
    from pacer_plus_core.recording.bag import typestore
    from pacer_plus_core.runtime.scenario import ScenarioError, parse_scenario
    from pacer_plus_core.tracks import TrackError, read_tracks

    out: list[_Channel] = []
    T = typestore().types  # noqa: N806

    def stamp(s):
        s = float(s) if isinstance(s, (int, float)) and np.isfinite(s) else 0.0
        return T["builtin_interfaces/msg/Time"](sec=int(min(max(s, 0), 2**31 - 1)), nanosec=0)

    def path_msg(rng, frame="map"):
        n = int(rng.integers(0, 8))
        poses = []
        for i in range(n):
            xy = rng.normal(0, 5, 2) if rng.random() < 0.8 else rng.choice(HOSTILE_FLOATS, 2)
            h = T["std_msgs/msg/Header"](stamp=stamp(i * rng.integers(0, 3)), frame_id=frame)
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(xy[0]), y=float(xy[1]), z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=h, pose=pose))
        hdr = T["std_msgs/msg/Header"](stamp=stamp(0), frame_id=str(rng.choice([frame, "odom", ""])))
        return T["nav_msgs/msg/Path"](header=hdr, poses=poses)

    try:
        from pacer_plus_ros.convert import MessageError, command_fields, joint_trajectory_to_clip, path_to_trajectory
    except ImportError:  # the ROS package is not importable here: its channels are skipped
        MessageError = None  # noqa: N806
    if MessageError is not None:
        out.append(_Channel("ros_path", lambda rng: (path_msg(rng), float(rng.choice([1.2, 0.0, -1.0, 40.0]))),
                            lambda x: path_to_trajectory(x[0], "map", x[1]), (MessageError,), _finite_traj))

        def joint_msg(rng):
            names = [str(rng.choice(["R_Elbow_y", "R_Elbow", "L_Wrist_x", "Nope", "", "Head", "R_Shoulder_z"]))
                     for _ in range(rng.integers(0, 4))]  # fmt: skip
            pts = []
            for k in range(rng.integers(0, 5)):
                width = len(names) if rng.random() < 0.7 else int(rng.integers(0, 6))
                pos = rng.normal(0, 1, width)
                if rng.random() < 0.2 and width:
                    pos[rng.integers(width)] = rng.choice(HOSTILE_FLOATS)
                t = float(k * rng.choice([0.1, 0.0, -0.1, 0.5]))
                pts.append(T["trajectory_msgs/msg/JointTrajectoryPoint"](
                    positions=pos, velocities=np.zeros(0), accelerations=np.zeros(0), effort=np.zeros(0),
                    time_from_start=T["builtin_interfaces/msg/Duration"](sec=int(np.floor(t)),
                                                                          nanosec=int((t % 1) * 1e9))))  # fmt: skip
            h = T["std_msgs/msg/Header"](stamp=stamp(0), frame_id="")
            return T["trajectory_msgs/msg/JointTrajectory"](header=h, joint_names=names, points=pts)

        out.append(_Channel("ros_joint_trajectory", joint_msg, joint_trajectory_to_clip, (MessageError,),
                            lambda v: bool(np.all(np.isfinite(v[0].local_rot)) and v[1])))  # fmt: skip
        cmd_type = T.get("pacer_plus/msg/PedestrianCommand")
        if cmd_type is not None:
            fields = dict(cmd_type.__dataclass_fields__)

            def command(rng):
                kw = {}
                for name, f in fields.items():
                    if name == "path":
                        kw[name] = path_msg(rng)
                    elif name == "joints":
                        kw[name] = [str(rng.choice(["R_Elbow", "Head", "nope", ""])) for _ in range(rng.integers(3))]
                    elif "str" in str(f.type):
                        kw[name] = str(rng.choice(["a", "", "b c", "x/y", "wave_right", "upper", "female", "?"]))
                    elif "bool" in str(f.type):
                        kw[name] = bool(rng.random() < 0.5)
                    elif "int" in str(f.type):
                        kw[name] = int(rng.integers(0, 4))
                    else:
                        kw[name] = float(rng.choice(HOSTILE_FLOATS)) if rng.random() < 0.3 else float(rng.normal(1, 1))
                return cmd_type(**kw)

            def good_command(v):
                return all(np.isfinite(v[k]) for k in ("height", "mass") if k in v) and (
                    "trajectory" not in v or _finite_traj(v["trajectory"]))

            defaults = {"speed": 1.2, "height": 1.7, "mass": 70.0, "sex": "male"}
            out.append(_Channel("ros_command", command, lambda m: command_fields(m, "map", defaults), (MessageError,),
                                good_command))  # fmt: skip

    def scenario(rng):
        if rng.random() < 0.3:  # a valid scenario with one field replaced (boundary values, wrong types)
            doc = {"duration": 5.0, "terrain": "flat", "pedestrians": [
                {"id": "a", "path": [[0.0, 0.0], [3.0, 0.0]], "speed": 1.2}]}
            ped = doc["pedestrians"][0]
            key = str(rng.choice(["id", "path", "speed", "content", "parts", "mode", "start", "end", "duration"]))
            if rng.random() < 0.5:
                (doc if key == "duration" else ped)[key] = _value(rng)
            return yaml.safe_dump(doc)
        doc = {str(k): _value(rng) for k in rng.choice(["duration", "terrain", "seed", "pedestrians", "vehicles"],
                                                   rng.integers(0, 5), replace=False)}  # fmt: skip
        if rng.random() < 0.7:
            doc["pedestrians"] = [{str(k): _value(rng) for k in rng.choice(
                ["id", "path", "speed", "content", "parts", "mode", "start", "end", "body"], rng.integers(1, 6),
                replace=False)} for _ in range(rng.integers(0, 3))]  # fmt: skip
            for p in doc["pedestrians"]:
                if rng.random() < 0.6:
                    p["path"] = rng.normal(0, 4, (int(rng.integers(0, 5)), 2)).tolist()
        return yaml.safe_dump(doc) if rng.random() < 0.9 else bytes(rng.integers(0, 256, 80, dtype=np.uint8)).decode(
            "latin-1")

    def parse_yaml(text, fn):
        try:
            doc = yaml.safe_load(io.StringIO(text))
        except yaml.YAMLError as exc:
            raise ValueError(f"not YAML: {str(exc).splitlines()[0]}") from None
        return fn(doc)

    out.append(_Channel("scenario_yaml", scenario, lambda s: parse_yaml(s, parse_scenario), (ScenarioError, ValueError),
                        lambda v: all(np.isfinite(p.trajectory.points).all() for p in v.pedestrians)))  # fmt: skip

    def suite(rng):
        keys = ["name", "terrain", "trajectory_seed", "speed", "part", "content", "duration", "waypoints"]
        cases = [{str(k): _value(rng) for k in rng.choice(keys, rng.integers(1, 6), replace=False)}
                 for _ in range(rng.integers(0, 3))]  # fmt: skip
        return yaml.safe_dump({"cases": cases} if rng.random() < 0.9 else cases)

    def parse_suite(text):
        f = work / "suite.yaml"
        f.write_text(text)
        return load_suite(str(f))

    def good_suite(cases):
        return all(isinstance(c.name, str) and np.isfinite(c.speed) and np.isfinite(c.duration) for c in cases)

    out.append(_Channel("suite_yaml", suite, parse_suite, (SuiteError, ValueError), good_suite))

    frame = [0.0333, 0.0, 0.85, 0.0, 1, 0, 0, 0] + [1, 0, 0, 0] * 3 + [-0.5] + [1, 0, 0, 0] * 2 + [0.0]
    frame += [1, 0, 0, 0] + [0.0] + [1, 0, 0, 0] * 2 + [0.0]
    smpl = io.BytesIO()
    np.savez(smpl, poses=np.zeros((20, 72)), trans=np.zeros((20, 3)), mocap_framerate=30.0)
    bvh = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0", "  CHANNELS 6 Xposition Yposition Zposition Zrotation "
           "Xrotation Yrotation", "  JOINT Spine", "  {", "    OFFSET 0 10 0", "    CHANNELS 3 Zrotation Xrotation "
           "Yrotation", "    End Site", "    {", "      OFFSET 0 10 0", "    }", "  }", "}", "MOTION", "Frames: 2",
           "Frame Time: 0.033333", *["0 90 0 0 0 0 0 0 0"] * 2]  # fmt: skip
    seeds = {".bvh": "\n".join(bvh).encode(), ".txt": json.dumps({"Loop": "none", "Frames": [frame] * 10}).encode(),
             ".npz": smpl.getvalue()}  # fmt: skip

    def motion(rng):
        suffix = str(rng.choice(list(seeds)))
        return suffix, _mutate(seeds[suffix], rng) if seeds[suffix] and rng.random() < 0.8 else bytes(
            rng.integers(0, 256, rng.integers(0, 400), dtype=np.uint8))

    def parse_motion(x):
        f = work / f"motion{x[0]}"
        f.write_bytes(x[1])
        return load_motion_file(f)

    out.append(_Channel("motion_file", motion, parse_motion, (MotionError, ValueError),
                        lambda v: bool(np.all(np.isfinite(v.local_rot)) and np.all(np.isfinite(v.root_pos)))))

    csv = b"t,id,x,y\n" + b"".join(f"{i * 0.4:.1f},{i % 3},{i * 0.5:.2f},{i * 0.1:.2f}\n".encode() for i in range(30))
    eth = b"".join(f"{i * 10} {i % 3} {i * 0.5:.2f} 0 {i * 0.1:.2f} 0 0 0\n".encode() for i in range(30))
    trajnet = b"".join(json.dumps({"track": {"f": i * 10, "p": i % 3, "x": i * 0.5, "y": 0.1 * i}}).encode() + b"\n"
                       for i in range(30))  # fmt: skip
    tracks = {"csv": csv, "eth": eth, "trajnet": trajnet}

    def track(rng):
        fmt = str(rng.choice(list(tracks)))
        return fmt, _mutate(tracks[fmt], rng)

    def parse_track(x):
        f = work / f"tracks.{x[0]}"
        f.write_bytes(x[1])
        return read_tracks(f, x[0], fps=25.0)

    out.append(_Channel("track_file", track, parse_track, (TrackError, UnicodeDecodeError),
                        lambda v: all(np.isfinite(t.xy).all() and np.isfinite(t.t).all() for t in v)))  # fmt: skip
    policy_bytes = SHIPPED_POLICY.read_bytes() if SHIPPED_POLICY.is_file() else b""

    def policy(rng):
        b = bytearray(policy_bytes)
        if b and rng.random() < 0.6:  # the JSON header (the first 8 bytes give its length) or the tensors
            for i in rng.integers(0, min(len(b), 4000 if rng.random() < 0.7 else len(b)), rng.integers(1, 4)):
                b[i] = int(rng.integers(256))
            return bytes(b)
        return _mutate(policy_bytes, rng)

    def parse_policy(blob):
        f = work / "policy.safetensors"
        f.write_bytes(blob)
        return Policy(f)

    def good_policy(v):
        obs = np.zeros((1, v.model.norm.mean.shape[0]), dtype=np.float32)
        return bool(np.all(np.isfinite(v(obs))))

    if policy_bytes:
        out.append(_Channel("policy_file", policy, parse_policy, (PolicyError,), good_policy))
    return out


def fuzz_channels(inputs: int, seed: int = 0, only: tuple[str, ...] = ()) -> dict:
    """``inputs`` generated inputs through every channel; per channel the outcome counts."""
    import logging

    from pacer_plus_core.motion.library import shipped_library

    logging.disable(logging.WARNING)  # warnings of accepted inputs (e.g. clamped speeds) would flood the output
    from pacer_plus_core.motion.io import resolve_content

    # loaded once (seconds) before any input is timed: content names and free text resolve against them
    shipped_library()
    with contextlib.suppress(Exception):
        resolve_content("a person waving")  # the text-to-content embedding
    report = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for ch in _channels(Path(tmp)):
                if only and ch.name not in only:
                    continue
                rng = np.random.default_rng([seed, sum(map(ord, ch.name))])
                counts = dict.fromkeys(("inputs", "accepted", "rejected", "crashes", "hangs", "silent_accepts"), 0)
                examples: list[str] = []
                # warm-up, not counted: the first call loads what parsing needs (motion library, torch)
                with contextlib.suppress(Exception):
                    ch.parse(ch.make(np.random.default_rng(seed)))
                for _ in range(inputs):
                    x = ch.make(rng)
                    t0 = time.perf_counter()
                    kind = "accepted"
                    try:
                        value = ch.parse(x)
                        if not ch.valid(value):
                            kind = "silent_accepts"
                    except ch.errors as exc:
                        msg = str(exc)
                        lines = msg.strip().splitlines()  # one line per problem, each naming its field
                        ok = lines and all(": " in ln and "Traceback" not in ln for ln in lines)
                        kind = "rejected" if ok else "crashes"
                        if kind == "crashes" and len(examples) < 3:
                            examples.append(f"{type(exc).__name__} over several lines: {msg[:160]!r}")
                    except Exception as exc:
                        kind = "crashes"
                        if len(examples) < 3:
                            examples.append(f"{type(exc).__name__}: {str(exc)[:160]}")
                    if time.perf_counter() - t0 > HANG_S:
                        kind = "hangs"
                    counts["inputs"] += 1
                    counts[kind] += 1
                if examples:
                    counts["crash_examples"] = examples
                report[ch.name] = counts
    finally:
        logging.disable(logging.NOTSET)
    return report


# -- faults ------------------------------------------------------------------------------------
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

    from pacer_plus_core.recording.bag import repair

    rng = np.random.default_rng(seed)
    repaired, lost = 0, []
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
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
            except Exception:
                lost.append(float("inf"))
    return {"trials": trials, "repaired": repaired, "max_lost_s": round(max(lost), 3) if lost else None}


def disk_full() -> dict:
    """A recording onto a full 600 kB tmpfs: one clear error line, and the frames before it readable."""
    from contextlib import redirect_stderr

    from rosbags.highlevel import AnyReader

    from pacer_plus_core.cli import main
    from pacer_plus_core.recording.bag import repair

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
    """``n`` kinematic walkers' paths: 8 m at 0.3-0.6 m/s from random points of a flat 20 m terrain's middle."""
    from pacer_plus_core.trajectory import Trajectory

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
    from pacer_plus_core import conventions as cv
    from pacer_plus_core.runtime import Simulation
    from pacer_plus_core.trajectory import Trajectory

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
    from pacer_plus_core.runtime import Simulation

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


def soak(minutes: float, pedestrians: int = 50, physics: bool = True) -> dict:
    """``pedestrians`` walking with recording for ``minutes`` simulated minutes; memory every minute."""
    from pacer_plus_core import conventions as cv
    from pacer_plus_core.recording import BagRecorder
    from pacer_plus_core.runtime import Simulation
    from pacer_plus_core.runtime.session import default_policy
    from pacer_plus_core.terrain import make_terrain
    from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory_on

    policy = default_policy() if physics else None
    terrain = make_terrain("curb", seed=0, size=40.0)
    sim = Simulation(terrain, policy=policy, threads=2)
    rng = np.random.default_rng(3)
    cfg = SamplerConfig(duration=40.0, speed_range=(0.8, 1.4), stop_rate=0.0)
    for i in range(pedestrians):
        sim.add(f"s{i}", sample_trajectory_on(rng, terrain, cfg), mode="physics" if policy else "kinematic")
    samples, rates = [], []
    asked: set[int] = set()
    last_path: dict[str, float] = {}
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
                        if id(p.trajectory) not in asked and sim.time - last_path.get(p.pid, 0.0) > 41.0:
                            asked.add(id(p.trajectory))
                            last_path[p.pid] = sim.time
                            sim.request_path(p.pid, sample_trajectory_on(rng, terrain, cfg, start=p.pos[0, :2]))
                rates.append(60.0 / (time.perf_counter() - t0))
                samples.append(_rss_mb())
        finally:
            rec.close()
            sim.close()
    ref = samples[min(4, len(samples) - 1)]  # minute 5 (or the first sample of a shorter run)
    return {"minutes": len(samples), "pedestrians": pedestrians, "mode": "physics" if policy else "kinematic",
            "rss_mb": [round(v, 1) for v in samples], "rss_growth_pct": round(100.0 * (samples[-1] - ref) / ref, 2),
            "realtime_factor": [round(r, 3) for r in rates],
            "rate_drop_pct": round(100.0 * (rates[min(4, len(rates) - 1)] - rates[-1]) / rates[min(4, len(rates) - 1)],
                                   2),
            "falls": sim.falls}  # fmt: skip


def run_all(inputs: int, trials: int, churn_cycles: int, flood_seconds: float, soak_minutes: float,
            soak_pedestrians: int, physics: bool) -> dict:  # fmt: skip
    """Every part at the given size (``soak_minutes`` 0: no soak)."""
    out = {"channels": fuzz_channels(inputs), "bag_kill": bag_kill(trials), "disk_full": disk_full(),
           "flood": flood(seconds=flood_seconds), "churn": churn(churn_cycles)}  # fmt: skip
    out["soak"] = soak(soak_minutes, soak_pedestrians, physics) if soak_minutes > 0 else None
    return out
