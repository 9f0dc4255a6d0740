"""Property-based fuzzing of the input channels (hypothesis): every input ends accepted and valid,
or rejected with a one-line error naming the field — never another exception."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pacer_plus_core.motion.io import load_motion_file
from pacer_plus_core.motion.library import MotionError
from pacer_plus_core.policy import Policy, PolicyError
from pacer_plus_core.recording.bag import typestore
from pacer_plus_core.runtime.scenario import ScenarioError, parse_scenario
from pacer_plus_core.tracks import TrackError, read_tracks
from pacer_plus_ros.convert import MessageError, joint_trajectory_to_clip, path_to_trajectory

T = typestore().types
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**9, 10**9),
                    st.sampled_from(["nan", "inf", "-1e400", "", "abc", "1e308"]))  # fmt: skip


def _one_line(exc: Exception) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg.strip() and "Traceback" not in msg, msg


@FAST
@given(rows=st.lists(st.tuples(numbers, st.text(max_size=4), numbers, numbers), max_size=12),
       header=st.sampled_from(["t,id,x,y", "id,t,y,x,heading", "t;id;x;y", "x,y", ""]))  # fmt: skip
def test_csv_tracks(tmp_path_factory, rows, header):
    path = tmp_path_factory.mktemp("csv") / "t.csv"
    sep = ";" if ";" in header else ","
    path.write_text(header + "\n" + "".join(sep.join(str(v) for v in r) + "\n" for r in rows))
    try:
        tracks = read_tracks(path, "csv")
    except TrackError as exc:
        _one_line(exc)
        assert str(exc).startswith(str(path))
        return
    for tr in tracks:
        assert np.all(np.isfinite(tr.t)) and np.all(np.isfinite(tr.xy)) and np.all(np.diff(tr.t) > 0)


@FAST
@given(blob=st.binary(max_size=400), fmt=st.sampled_from(["csv", "eth", "trajnet"]))
def test_garbage_track_files(tmp_path_factory, blob, fmt):
    path = tmp_path_factory.mktemp("g") / f"g.{fmt}"
    path.write_bytes(blob)
    try:
        read_tracks(path, fmt)
    except TrackError as exc:
        _one_line(exc)


scalars = st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=8))
values = st.recursive(scalars, lambda c: st.one_of(st.lists(c, max_size=4), st.dictionaries(st.text(max_size=6), c,
                                                                                            max_size=4)),
                      max_leaves=12)  # fmt: skip
PED_FIELDS = ("id", "speed", "times", "start", "end", "mode", "parts", "body")
pedestrian = st.fixed_dictionaries({"path": st.one_of(values, st.lists(st.lists(numbers, min_size=2, max_size=2),
                                                                       max_size=4))},
                                   optional=dict.fromkeys(PED_FIELDS, values))  # fmt: skip


@FAST
@given(doc=st.fixed_dictionaries({}, optional={"duration": values, "terrain": values, "seed": values,
                                               "pedestrians": st.one_of(values, st.lists(pedestrian, max_size=3)),
                                               "camera": values, "bogus": values}))  # fmt: skip
def test_scenarios(doc):
    try:
        sc = parse_scenario(doc, "fuzz.yaml")
    except ScenarioError as exc:
        for line in str(exc).splitlines():
            assert line.startswith("fuzz.yaml"), line
        return
    assert sc.pedestrians and math.isfinite(sc.duration)
    for p in sc.pedestrians:
        assert np.all(np.isfinite(p.trajectory.points))


@FAST
@given(blob=st.binary(max_size=600), suffix=st.sampled_from([".bvh", ".txt", ".npz", ".json"]))
def test_garbage_motion_files(tmp_path_factory, blob, suffix):
    path = tmp_path_factory.mktemp("m") / f"m{suffix}"
    path.write_bytes(blob)
    try:
        load_motion_file(path)
    except MotionError as exc:
        _one_line(exc)


def test_truncated_and_hostile_motion_files(tmp_path):
    bvh = tmp_path / "cut.bvh"
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition")
    npz = tmp_path / "bad.npz"
    np.savez(npz, poses=np.full((3, 72), np.nan), trans=np.zeros((3, 3)))
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, poses=np.zeros((3, 7), dtype=np.int8), trans="no")
    for f in (bvh, npz, wrong):
        with pytest.raises(MotionError) as err:
            load_motion_file(f)
        _one_line(err.value)


SHIPPED = Path(__file__).resolve().parents[1] / "pacer_plus_core" / "policy" / "data" / "pedestrian.safetensors"


@FAST
@given(where=st.integers(0, 4000), value=st.integers(0, 255), cut=st.one_of(st.none(), st.integers(0, 4000)))
def test_tampered_policy_files(tmp_path_factory, where, value, cut):
    data = bytearray(SHIPPED.read_bytes())
    data[where % len(data)] = value  # mostly the JSON header and the metadata
    if cut is not None:
        data = data[:cut]
    path = tmp_path_factory.mktemp("p") / "p.safetensors"
    path.write_bytes(bytes(data))
    try:
        Policy(path)
    except PolicyError as exc:
        _one_line(exc)


def _path(points, stamps):
    h0 = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="map")
    poses = []
    for (x, y), s in zip(points, stamps, strict=True):
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=int(s), nanosec=0), frame_id="map")
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                           orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
        poses.append(T["geometry_msgs/msg/PoseStamped"](header=h, pose=pose))
    return T["nav_msgs/msg/Path"](header=h0, poses=poses)


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@FAST
@given(pts=st.lists(st.tuples(floats, floats), max_size=8), stamps=st.lists(st.integers(0, 100), max_size=8),
       speed=st.floats(-2, 5))  # fmt: skip
def test_ros_paths(pts, stamps, speed):
    stamps = (stamps + [0] * len(pts))[: len(pts)]
    try:
        traj = path_to_trajectory(_path(pts, stamps), "map", speed)
    except MessageError as exc:
        _one_line(exc)
        return
    assert np.all(np.isfinite(traj.points)) and np.all(np.diff(traj.times) > 0)


@FAST
@given(names=st.lists(st.sampled_from(["R_Elbow_y", "R_Elbow", "L_Wrist_x", "Nope", "", "Head"]), max_size=4),
       rows=st.lists(st.lists(floats, max_size=6), max_size=4),
       times=st.lists(st.floats(0, 5), max_size=4))  # fmt: skip
def test_ros_joint_trajectories(names, rows, times):
    times = (times + [0.0] * len(rows))[: len(rows)]
    pts = [T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.asarray(r, dtype=float), velocities=np.zeros(0), accelerations=np.zeros(0), effort=np.zeros(0),
        time_from_start=T["builtin_interfaces/msg/Duration"](sec=int(t), nanosec=round((t % 1) * 1e9)))
        for r, t in zip(rows, times, strict=True)]  # fmt: skip
    h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
    msg = T["trajectory_msgs/msg/JointTrajectory"](header=h, joint_names=names, points=pts)
    try:
        clip, bodies = joint_trajectory_to_clip(msg)
    except MessageError as exc:
        _one_line(exc)
        return
    assert np.all(np.isfinite(clip.local_rot)) and bodies


def test_yaml_round_trip_of_a_fuzzed_scenario_stays_valid(tmp_path):
    doc = {"duration": 5, "pedestrians": [{"id": "a", "path": [[0, 0], [3, 0]], "speed": 1.0}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(doc))
    assert parse_scenario(yaml.safe_load((tmp_path / "s.yaml").read_text()), "s.yaml").pedestrians[0].pid == "a"
