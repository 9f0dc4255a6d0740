"""Generated inputs through every input channel of the product, and how each ends (``fuzz_channels``)."""


from __future__ import annotations

import contextlib
import io
import json
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml

from pacer_plus_core.evaluation import SuiteError, load_suite
from pacer_plus_core.motion.io import load_motion_file, resolve_content
from pacer_plus_core.motion.library import MotionError, shipped_library
from pacer_plus_core.policy import SHIPPED_POLICY, Policy, PolicyError
from pacer_plus_core.recording.bag import typestore
from pacer_plus_core.reliability.cli_args import cli_channels
from pacer_plus_core.reliability.sumo_files import sumo_channels
from pacer_plus_core.runtime.scenario import ScenarioError, parse_scenario
from pacer_plus_core.tracks import TrackError, read_tracks

HANG_S = 5.0
"""An input that takes longer than this to accept or reject counts as a hang."""

HOSTILE_FLOATS = (float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 0.0, -0.0, 1e-320)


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
    ``valid(value)`` checks an accepted value. ``share``: the channel takes this share of the
    ``inputs`` asked for (at least one): the end-to-end channels run whole commands; an input that
    takes over ``hang_s`` is a hang.
    """

    def __init__(self, name: str, make: Callable, parse: Callable, errors: tuple, valid: Callable,
                 share: float = 1.0, hang_s: float = HANG_S) -> None:  # fmt: skip
        self.name, self.make, self.parse, self.errors, self.valid = name, make, parse, errors, valid
        self.share, self.hang_s = share, hang_s


def _finite_traj(t) -> bool:
    return bool(np.all(np.isfinite(t.points)) and np.all(np.isfinite(t.times)) and np.all(np.diff(t.times) > 0))


def _channels(work: Path) -> list[_Channel]:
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
        obs = np.zeros((1, v.obs_dim), dtype=np.float32)
        return bool(np.all(np.isfinite(v(obs))))

    if policy_bytes:
        out.append(_Channel("policy_file", policy, parse_policy, (PolicyError,), good_policy))
    out += [_Channel(*c) for c in cli_channels(work / "cli") + sumo_channels(work / "sumo")]
    return out


CHANNEL_NAMES = ("ros_path", "ros_joint_trajectory", "ros_command", "scenario_yaml", "suite_yaml", "motion_file",
                 "track_file", "policy_file", "cli_args", "cli_run", "sumo_network", "sumo_config", "sumo_run")
"""Every input channel, in the order they run (the ROS and SUMO ones only where those packages import)."""

ROS_CHANNELS = {"ros_path": "nav_msgs/msg/Path", "ros_joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
                "ros_command": "pacer_plus/msg/PedestrianCommand"}  # fmt: skip
"""The ROS input channels and their message types."""


def ros_inputs(count: int, seed: int = 0) -> list[tuple[str, str, bytes, bool]]:
    """``count`` generated ROS inputs for a live node, round-robin over ``ROS_CHANNELS``.

    Each is ``(channel, msgtype, CDR bytes, accepted)``: the bytes to deserialise with the client's
    own message classes, and whether the conversion layer (``pacer_plus_ros.convert``) accepts it
    (with the channel's default speed). Empty where the ROS package is not importable.
    """
    with tempfile.TemporaryDirectory() as tmp, np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chans = [c for c in _channels(Path(tmp)) if c.name in ROS_CHANNELS]
        if not chans:
            return []
        store, rng, out = typestore(), np.random.default_rng(seed), []
        for k in range(count):
            ch = chans[k % len(chans)]
            x = ch.make(rng)
            if ch.name == "ros_path":  # (message, speed): the node converts with its default speed
                msg, x = x[0], (x[0], 1.2)
            else:
                msg = x
            try:
                ok = bool(ch.valid(ch.parse(x)))
            except ch.errors:
                ok = False
            out.append((ch.name, ROS_CHANNELS[ch.name], bytes(store.serialize_cdr(msg, ROS_CHANNELS[ch.name])), ok))
        return out


def fuzz_channels(inputs: int, seed: int = 0, only: tuple[str, ...] = ()) -> dict:
    """``inputs`` generated inputs through every channel; per channel the outcome counts."""
    import logging

    logging.disable(logging.WARNING)  # warnings of accepted inputs (e.g. clamped speeds) would flood the output

    # loaded once (seconds) before any input is timed: content names and free text resolve against them
    shipped_library()
    with contextlib.suppress(Exception):
        resolve_content("a person waving")  # the text-to-content embedding
    report = {}
    unknown = set(only) - set(CHANNEL_NAMES)
    if unknown:
        raise ValueError(f"unknown channels: {', '.join(sorted(unknown))}; known: {', '.join(CHANNEL_NAMES)}")
    try:
        # numpy's warnings about hostile values (NaN, overflow) would flood standard error
        with tempfile.TemporaryDirectory() as tmp, np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for ch in _channels(Path(tmp)):
                if only and ch.name not in only:
                    continue
                rng = np.random.default_rng([seed, sum(map(ord, ch.name))])
                counts = dict.fromkeys(("inputs", "accepted", "rejected", "crashes", "hangs", "silent_accepts"), 0)
                examples: list[str] = []
                hang_examples: list[str] = []
                # warm-up, not counted: the first call loads what parsing needs (motion library, torch)
                with contextlib.suppress(Exception):
                    ch.parse(ch.make(np.random.default_rng(seed)))
                for _ in range(max(1, round(inputs * ch.share)) if inputs else 0):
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
                    if time.perf_counter() - t0 > ch.hang_s:
                        kind = "hangs"
                        if len(hang_examples) < 3:
                            hang_examples.append(f"{time.perf_counter() - t0:.1f} s: {repr(x)[:160]}")
                    counts["inputs"] += 1
                    counts[kind] += 1
                if examples:
                    counts["crash_examples"] = examples
                if hang_examples:
                    counts["hang_examples"] = hang_examples
                report[ch.name] = counts
    finally:
        logging.disable(logging.NOTSET)
    return report


