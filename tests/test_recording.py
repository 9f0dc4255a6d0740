"""The bag: three independent readers, byte-exact fast serialisation, Ctrl-C and crash safety."""

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.cli import main
from pacer_plus_core.recording import BagRecorder
from pacer_plus_core.recording.bag import _TS, CdrTemplate, _joint_state_build, _markers_builder, _tf_builder, repair


@pytest.fixture(scope="module")
def demo_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    summary_file = out / "summary.json"
    assert main(["demo", "--out", str(out), "--pedestrians", "3", "--seconds", "2", "--policy", "none",
                 "--no-progress", "--json"]) == 0  # fmt: skip
    summary_file.write_text("{}")
    return out / "bag"


def test_bag_reads_with_rosbags(demo_bag):
    frames = 2 * cv.CONTROL_HZ
    with AnyReader([demo_bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        for pid in "012":
            assert counts[f"/pedestrians/{pid}/joint_states"] == frames
            assert counts[f"/pedestrians/{pid}/robot_description"] == 1 and counts[f"/pedestrians/{pid}/path"] == 1
        assert counts["/tf"] == frames and counts["/pedestrians/markers"] == frames
        assert counts["/pedestrians/states"] == frames and counts["/tf_static"] == 1
        conn = next(c for c in reader.connections if c.topic == "/pedestrians/0/joint_states")
        msgs = [reader.deserialize(raw, conn.msgtype) for _, _, raw in reader.messages(connections=[conn])]
        assert list(msgs[0].name) == list(cv.JOINT_NAMES) and len(msgs[0].position) == 69
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs]
        assert np.allclose(np.diff(stamps), 1 / cv.CONTROL_HZ, atol=1e-6)  # simulation time
        assert np.ptp([m.position for m in msgs], axis=0).max() > 0.1  # the joints move


def test_bag_reads_with_mcap_ros2(demo_bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    topics, states = {}, None
    with next(demo_bag.glob("*.mcap")).open("rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if channel.topic == "/pedestrians/states":
                states = msg
    assert topics["/pedestrians/1/joint_states"] == 2 * cv.CONTROL_HZ
    assert [s.id for s in states.pedestrians] == ["0", "1", "2"]  # the custom type decodes
    assert states.pedestrians[0].mode == 1 and states.pedestrians[0].tracking_error < 0.05


def test_bag_metadata(demo_bag):
    info = yaml.safe_load((demo_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/pedestrians/states"]["topic_metadata"]["type"] == "pacer_plus/msg/PedestrianStateArray"
    assert topics["/tf"]["message_count"] == 2 * cv.CONTROL_HZ
    qos = {k: v["topic_metadata"]["offered_qos_profiles"][0] for k, v in topics.items()}
    assert qos["/tf"]["depth"] == 100 and qos["/tf_static"]["durability"] in (1, "transient_local")
    assert qos["/pedestrians/0/robot_description"]["durability"] in (1, "transient_local")
    assert qos["/pedestrians/0/joint_states"]["reliability"] in (1, "reliable")
    assert sum(t["message_count"] for t in topics.values()) == info["message_count"]


def test_templates_are_byte_exact():
    rng = np.random.default_rng(3)
    pids = ("a", "bb", "ccc")
    for build, size, msgtype in [(_tf_builder(pids, "map"), 3 * 24 * 7, "tf2_msgs/msg/TFMessage"),
                                 (_markers_builder(pids, "map", (0, 1, 2)), 3 * 24 * 3,
                                  "visualization_msgs/msg/MarkerArray"),
                                 (_joint_state_build, 138, "sensor_msgs/msg/JointState")]:  # fmt: skip
        tpl = CdrTemplate(build, size, msgtype)
        for t in (0.0, 12.345678, 1e5 + 0.5):
            v = rng.normal(size=size)
            sec = int(np.floor(t))
            expected = _TS.serialize_cdr(build(v, sec, round((t - sec) * 1e9) % 10**9), msgtype)
            assert tpl.serialize(v, t) == expected
            assert tpl.serialize_many(np.stack([v, v]), t) == [expected, expected]


@pytest.mark.parametrize("bodies", [cv.BODY_NAMES, cv.BODY_NAMES[:1]])
def test_the_tf_template_put_together_per_pedestrian_is_rosbags_message(bodies):
    """``tf_template`` (per-pedestrian blocks, ids written into layouts of their byte length) serialises
    to rosbags' own bytes: ids of one to 13 bytes, multi-byte UTF-8, one pedestrian and 40."""
    from pacer_plus_core.recording.bag import tf_template

    rng = np.random.default_rng(8)
    for pids in [("0",), ("a", "bb", "ccc", "7", "pedé", "x" * 13, "ü"), tuple(str(i) for i in range(40))]:
        size = len(pids) * len(bodies) * 7
        build = _tf_builder(pids, "world", bodies)
        tpl = tf_template(pids, "world", bodies)
        for t in (0.0, 98.7654321):
            v = rng.normal(size=size)
            sec = int(np.floor(t))
            assert tpl.serialize(v, t) == _TS.serialize_cdr(build(v, sec, round((t - sec) * 1e9) % 10**9),
                                                            "tf2_msgs/msg/TFMessage")  # fmt: skip


def test_the_markers_template_put_together_per_pedestrian_is_rosbags_message():
    """``markers_template`` (per-pedestrian blocks at both 8-byte phases, each with its id, marker id
    and colour written in) serialises to rosbags' own bytes."""
    from pacer_plus_core.recording.bag import markers_template

    rng = np.random.default_rng(9)
    for pids in [("0",), ("a", "bb", "ccc", "7", "pedé", "x" * 13, "ü", "1234", "12345"),
                 tuple(f"p{i}" for i in range(40))]:  # fmt: skip
        indices = tuple(int(i) for i in rng.integers(0, 5000, len(pids)))
        build = _markers_builder(pids, "world", indices)
        tpl = markers_template(pids, "world", indices)
        v = rng.normal(size=len(pids) * 24 * 3)
        expected = _TS.serialize_cdr(build(v, 3, 500_000_000), "visualization_msgs/msg/MarkerArray")
        assert tpl.serialize(v, 3.5) == expected


def test_state_array_template_matches_rosbags():
    from pacer_plus_core.recording.bag import STATE_NUMBERS, _states_builder

    rng = np.random.default_rng(4)
    pids, flags = ("x", "yy"), ((0, False, True, 3, True, False), (1, True, False, 0, False, True))
    build = _states_builder(pids, flags, "map")
    tpl = CdrTemplate(build, 2 * STATE_NUMBERS, "pacer_plus/msg/PedestrianStateArray")
    v = rng.normal(size=2 * STATE_NUMBERS)
    assert tpl.serialize(v, 3.25) == _TS.serialize_cdr(build(v, 3, 250_000_000), "pacer_plus/msg/PedestrianStateArray")


def _states(n, t):
    return [SimpleNamespace(pid=str(i), pos=np.full((24, 3), t + i), rot=rot.quat_identity((24,)),
                            hinge=np.full(69, t), hinge_vel=np.zeros(69)) for i in range(n)]  # fmt: skip


def _batch(n, t, seed=0):
    from pacer_plus_core.runtime import Mode, StateBatch

    rng = np.random.default_rng(seed)
    return StateBatch([f"p{i}" for i in range(n)], [Mode.PHYSICS if i % 2 else Mode.KINEMATIC for i in range(n)],
                      rng.normal(size=(n, 24, 3)), rot.quat_normalize(rng.normal(size=(n, 24, 4))),
                      rng.normal(size=(n, 69)), rng.normal(size=(n, 69)), rng.normal(size=(n, 3)),
                      rng.normal(size=(n, 3)), rng.uniform(size=(n, 7)),
                      [(i == 1, False, i, i == 2, False) for i in range(n)], [("w",) if i else () for i in range(n)])


def test_a_state_batch_is_a_sequence_of_states_and_encodes_as_they_do():
    from pacer_plus_core.recording.bag import FrameEncoder
    from pacer_plus_core.runtime import PedestrianState, StateBatch

    batch = _batch(5, 1.0)
    states = list(batch)
    assert len(states) == 5 and all(isinstance(s, PedestrianState) for s in states)
    s = batch[-1]
    assert s.pid == "p4" and s.falls == 4 and s.warnings == ("w",) and s.mode == "kinematic"
    assert s.tracking_error == batch.numbers[4, 1] and s.assist_duty == batch.numbers[4, 6]
    assert np.array_equal(s.hinge, batch.hinge[4]) and [x.pid for x in batch[1:3]] == ["p1", "p2"]
    with pytest.raises(IndexError):
        batch[5]
    again = StateBatch.of(states)  # objects back to arrays: the same numbers
    for k in ("pos", "rot", "hinge", "hinge_vel", "vel", "angvel", "numbers"):
        assert np.array_equal(getattr(again, k), getattr(batch, k))
    assert again.flags == batch.flags and again.pids == batch.pids
    joined = StateBatch.join([_batch(2, 0.0, 1), StateBatch.empty(), batch])
    assert len(joined) == 7 and joined.pids[2:] == batch.pids and np.array_equal(joined.pos[2:], batch.pos)
    assert FrameEncoder().encode(2.5, batch) == FrameEncoder().encode(2.5, states)
    assert FrameEncoder().encode(2.5, StateBatch.empty()) == []


def test_frames_with_changing_pedestrians(tmp_path):
    with BagRecorder(tmp_path / "bag") as rec:
        for k in range(10):
            rec.write_frame(k / 30, _states(1 + k % 3, k / 30))
    with AnyReader([tmp_path / "bag"]) as reader:
        conn = next(c for c in reader.connections if c.topic == "/tf")
        sizes = [len(reader.deserialize(raw, conn.msgtype).transforms) for _, _, raw in reader.messages([conn])]
        assert sizes == [24 * (1 + k % 3) for k in range(10)]


def test_batched_frames_are_the_bytes_rosbags_writes(tmp_path, monkeypatch):
    """``write_frame`` appends a frame's messages in one batch; the file is byte for byte the one
    rosbags' per-message ``Writer.write`` makes (chunks closed on the flush and at 1 MiB alike)."""
    from pacer_plus_core.recording import bag as bag_mod

    def frames(rec):
        for k in range(50):  # 1.7 s: a flush, and 60 pedestrians' frames pass 1 MiB within a chunk
            rec.write_frame(k / 30, _states(60 if k > 40 else 2 + k % 3, k / 30))

    with BagRecorder(tmp_path / "batched" / "bag") as rec:  # the same bag name: metadata names the file
        frames(rec)

    def one_by_one(writer, conn_ids, timestamp, datas):
        conns = {c.id: c for c in writer.connections}
        for cid, data in zip(conn_ids, datas, strict=True):  # (a frame's joint states come as rows of an array)
            writer.write(conns[cid], timestamp, bytes(data))

    monkeypatch.setattr(bag_mod, "append_messages", one_by_one)
    with BagRecorder(tmp_path / "plain" / "bag") as rec:
        frames(rec)
    batched, plain = ((tmp_path / d / "bag" / "bag.mcap").read_bytes() for d in ("batched", "plain"))
    assert len(batched) > 2**21 and batched == plain
    meta = [yaml.safe_load((tmp_path / d / "bag" / "metadata.yaml").read_text()) for d in ("batched", "plain")]
    assert meta[0] == meta[1] and meta[0]["rosbag2_bagfile_information"]["message_count"] > 50 * 4


def _mcap_contents(path: Path) -> dict:
    """Schemas, channels (their metadata's YAML loaded), messages and metadata records of an MCAP file."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.id: (c.topic, c.schema_id, c.message_encoding, dict(c.metadata))
                    for c in summary.channels.values()}  # fmt: skip
        schemas = {s.id: (s.name, s.encoding, s.data) for s in summary.schemas.values()}
        messages = [(m.channel_id, m.log_time, m.publish_time, m.data) for _, _, m in reader.iter_messages()]
        meta = [(r.name, {k: yaml.safe_load(v) for k, v in r.metadata.items()}) for r in reader.iter_metadata()]
    return {"channels": channels, "schemas": schemas, "messages": messages, "metadata": meta}


def test_the_libyaml_emitter_writes_what_rosbags_own_writes(tmp_path, monkeypatch):
    """QoS profiles and metadata dumped by libyaml (``chunks.libyaml_emitter``): the same schemas,
    channels, QoS text and messages as with rosbags' ruamel emitter, and metadata that loads to the
    same document (libyaml keeps a long scalar on its key's line where ruamel folds it)."""
    from pacer_plus_core.recording import bag as bag_mod

    def record(out):
        with BagRecorder(out) as rec:
            rec.add_static()
            for i in range(3):
                rec.add_pedestrian(f"p{i}", 0.0, "<robot name='p'/>", np.array([[0.0, 0.0], [1.0, 2.0]]))
            for k in range(40):
                rec.write_frame(k / 30, _batch(3 + k % 2, k / 30, seed=k))

    record(tmp_path / "libyaml" / "bag")
    monkeypatch.setattr(bag_mod, "libyaml_emitter", contextlib.nullcontext)
    record(tmp_path / "ruamel" / "bag")
    fast, own = (_mcap_contents(tmp_path / d / "bag" / "bag.mcap") for d in ("libyaml", "ruamel"))
    assert fast == own and len(own["messages"]) > 40 * 4 and own["metadata"][0][0] == "rosbag2"
    qos = [c[3]["offered_qos_profiles"] for c in own["channels"].values()]
    assert qos == [c[3]["offered_qos_profiles"] for c in fast["channels"].values()] and "transient_local" in qos[0]
    meta = [yaml.safe_load((tmp_path / d / "bag" / "metadata.yaml").read_text()) for d in ("libyaml", "ruamel")]
    topics = meta[0]["rosbag2_bagfile_information"]["topics_with_message_count"]
    # /tf_static, three pedestrians' latched pair, four joint states, /tf, markers, states
    assert meta[0] == meta[1] and len(topics) == 1 + 2 * 3 + 4 + 3


def test_a_block_of_messages_is_written_as_the_same_messages_one_by_one(tmp_path):
    """``append_messages`` with an ``(N, L)`` array: rosbags' records and chunks, across 1 MiB chunk ends."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from pacer_plus_core.recording.chunks import append_messages

    rng = np.random.default_rng(5)
    blocks = [rng.integers(0, 256, size=(n, 700), dtype=np.uint8) for n in (1200, 5, 2500)]  # > 1 MiB each
    files = []
    for how in ("block", "bytes"):
        w = Writer(tmp_path / how / "bag", version=9, storage_plugin=StoragePlugin.MCAP)
        w.open()
        conns = [w.add_connection(f"/t{i}", "std_msgs/msg/String", typestore=_TS) for i in range(7)]
        for k, b in enumerate(blocks):
            ids = [conns[i % 7].id for i in range(len(b))]
            if how == "block":
                append_messages(w, ids, 10 + k, b)
            else:
                for cid, row in zip(ids, b, strict=True):
                    w.write(next(c for c in conns if c.id == cid), 10 + k, row.tobytes())
        w.close()
        files.append((tmp_path / how / "bag" / "bag.mcap").read_bytes())
    assert len(files[0]) > 2.5 * 2**20 and files[0] == files[1]


# long enough that the run cannot finish before the signal, however fast the machine is
_RUN = [sys.executable, "-m", "pacer_plus_core.cli", "run", "sidewalk_crowd", "--policy", "none", "--seconds", "600",
        "--no-progress", "--json"]  # fmt: skip


def _start(out: Path) -> subprocess.Popen:
    return subprocess.Popen([*_RUN, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_frames(out: Path, seconds: float = 120.0) -> None:
    deadline = time.monotonic() + seconds
    mcap = out / "bag" / "bag.mcap"
    while time.monotonic() < deadline:  # a few flushed chunks of frames
        if mcap.exists() and mcap.stat().st_size > 400_000:
            return
        time.sleep(0.2)
    raise AssertionError("the run wrote no frames")


def test_ctrl_c_leaves_a_valid_bag(tmp_path):
    proc = _start(tmp_path)
    try:
        _wait_for_frames(tmp_path)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    summary = json.loads(out)
    assert summary["interrupted"] and 0 < summary["sim_seconds"] < 600
    with AnyReader([tmp_path / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/pedestrians/p0/joint_states"] == round(summary["sim_seconds"] * cv.CONTROL_HZ)


def test_crash_loses_at_most_a_second(tmp_path):
    proc = _start(tmp_path)
    try:
        _wait_for_frames(tmp_path)
        time.sleep(1.0)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        proc.kill()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()  # a crash: no summary, no metadata
    fixed = repair(tmp_path / "bag", tmp_path / "repaired")
    with AnyReader([fixed]) as reader:
        conn = next(c for c in reader.connections if c.topic == "/pedestrians/p0/joint_states")
        times = [ts for _, ts, _ in reader.messages([conn])]
    assert len(times) >= cv.CONTROL_HZ  # at least a second of frames survived
    assert np.allclose(np.diff(times), 1e9 / cv.CONTROL_HZ, atol=1e3)  # contiguous: only the tail is lost


def test_video_draws_extra_shapes_and_keeps_the_near_ground(tmp_path):
    """Cars (extra shapes) show up in the video; a large scene does not clip the ground under the camera."""
    import imageio.v2 as imageio
    import mujoco

    from pacer_plus_core.env.scene import scene_model
    from pacer_plus_core.humanoid.body import BodyParams, design_body
    from pacer_plus_core.rendering import render_pedestrian_video
    from pacer_plus_core.terrain import Terrain, TerrainKind

    big = Terrain(np.zeros((801, 801)), 0.5, (-200.0, -200.0), np.ones((801, 801), dtype=bool), TerrainKind.FLAT)
    scene = scene_model(design_body(BodyParams()), big)
    cam = {"lookat": [0.0, 0.0, 0.8], "distance": 7.0, "elevation": -20.0}
    car = np.array([[mujoco.mjtGeom.mjGEOM_BOX, 0.0, 0.0, 0.85, 0.3, 2.25, 0.9, 0.7, 1.0, 0.0, 0.0, 1.0]])
    frames = []
    for extras in (None, [car]):
        out = render_pedestrian_video([[]], scene, tmp_path / f"v{extras is None}.mp4", fps=10, camera=cam,
                                      progress=False, extras=extras)  # fmt: skip
        frames.append(imageio.get_reader(out).get_data(0).astype(float))
    plain, with_car = frames
    assert plain[-20:].mean() > 15  # the ground right below the view is drawn, not a black band
    changed = np.abs(with_car - plain).sum(axis=-1) > 60
    assert changed.sum() > 3000, changed.sum()  # a 4.5 m box at 7 m covers a good part of the frame


def test_a_full_disk_gives_one_clear_line_and_the_frames_before_stay_readable(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=600k", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("mounting a small tmpfs needs root")
    try:
        err = tmp_path / "err.txt"
        with open(err, "w") as f, contextlib.redirect_stderr(f):
            assert main(["run", "crossing", "--policy", "none", "--out", str(disk / "out"), "--no-progress"]) == 2
        lines = [ln for ln in err.read_text().splitlines() if ln.startswith("pacer-plus run: error:")]
        assert len(lines) == 1 and "No space left" in lines[0] and "bag repair" in lines[0], err.read_text()
        assert "Traceback" not in err.read_text()
        out = repair(disk / "out" / "bag", tmp_path / "repaired")
        with AnyReader([out]) as reader:
            assert sum(1 for _ in reader.messages()) > 100  # the frames written before the disk filled
        assert subprocess.run(["umount", str(disk)]).returncode == 0  # no file left open on it
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_write_behind_writes_every_byte_in_order_and_reports_a_failed_write(tmp_path):
    """``WriteBehind``: the file's bytes and ``tell()`` are those of direct writes; a write the disk
    refuses is raised by the next flush and by close, and the file is closed all the same."""
    from pacer_plus_core.recording.writebehind import WriteBehind

    rng = np.random.default_rng(3)
    parts = [rng.integers(0, 256, size=int(n), dtype=np.uint8).tobytes() for n in rng.integers(1, 300_000, 200)]
    with open(tmp_path / "direct", "wb") as f:
        for b in parts:
            f.write(b)
    raw = open(tmp_path / "behind", "wb")  # noqa: SIM115 (the wrapper closes it)
    out = WriteBehind(raw)
    for k, b in enumerate(parts):
        out.write(memoryview(b) if k % 2 else b)
        if k == 100:
            out.flush()
            assert (tmp_path / "behind").stat().st_size == sum(map(len, parts[:101]))
    assert out.tell() == sum(map(len, parts))
    out.close()
    assert raw.closed and (tmp_path / "behind").read_bytes() == (tmp_path / "direct").read_bytes()

    class Full(io.BytesIO):  # a disk that takes 1 kB
        def write(self, b):
            if self.tell() + len(b) > 1024:
                raise OSError(28, "No space left on device")
            return super().write(b)

    full = Full()
    out = WriteBehind(full)
    out.write(b"x" * 1000)
    out.write(b"y" * 100)  # refused
    with pytest.raises(OSError, match="No space"):
        out.flush()
    with pytest.raises(OSError, match="No space"):
        out.write(b"z")
    with pytest.raises(OSError, match="No space"):
        out.close()
    assert full.closed
