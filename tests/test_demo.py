import json
from pathlib import Path

import yaml
from rosbags.highlevel import AnyReader

from pacer_plus_core import conventions as cv
from pacer_plus_core.cli import main


def test_demo_bag_reads_back(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--pedestrians", "2", "--seconds", "2", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "KINEMATIC" in captured.err  # the fallback is said loudly
    for key in ("pedestrians", "sim_seconds", "wall_seconds", "realtime_factor", "falls", "bag"):
        assert key in summary
    bag = Path(summary["bag"])
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    frames = 2 * cv.CONTROL_HZ
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts["/pedestrians/0/joint_states"] == frames and counts["/pedestrians/1/joint_states"] == frames
        assert counts["/tf"] == frames and counts["/pedestrians/markers"] == frames
        assert counts["/pedestrians/0/robot_description"] == 1 and counts["/pedestrians/1/path"] == 1
        conn = next(c for c in reader.connections if c.topic == "/pedestrians/0/joint_states")
        _, _, raw = next(reader.messages(connections=[conn]))
        msg = reader.deserialize(raw, conn.msgtype)
        assert list(msg.name) == list(cv.JOINT_NAMES) and len(msg.position) == 69
        tf_conn = next(c for c in reader.connections if c.topic == "/tf")
        _, _, raw = next(reader.messages(connections=[tf_conn]))
        tf = reader.deserialize(raw, tf_conn.msgtype)
        assert {t.child_frame_id for t in tf.transforms} >= {"ped_0/Pelvis", "ped_1/R_Hand"}
    assert Path(summary["video"]).read_bytes()[:3] == b"GIF"


def test_bag_qos_profiles(tmp_path):
    import numpy as np

    from pacer_plus_core import rotations as rot
    from pacer_plus_core.recording import BagRecorder

    rec = BagRecorder(tmp_path / "bag")
    rec.add_pedestrian("7", 0.0, "<robot name='p'/>", np.zeros((2, 2)))
    rec.write_frame(0.0, {"7": (np.zeros((24, 3)), rot.quat_identity((24,)), np.zeros(69), np.zeros(69))})
    rec.close()
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    topics = [t["topic_metadata"] for t in info["topics_with_message_count"]]
    qos = {t["name"]: t["offered_qos_profiles"] for t in topics}
    assert qos["/tf"][0]["depth"] == 100
    assert qos["/pedestrians/7/robot_description"][0]["durability"] in (1, "transient_local")
    assert qos["/pedestrians/7/joint_states"][0]["reliability"] in (1, "reliable")
