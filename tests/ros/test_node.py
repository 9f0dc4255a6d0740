"""The pedestrian node with real rclpy, inside a loopback-only network namespace.

Run through ``scripts/ros-ci-test`` (``make test`` does), which builds the interfaces with colcon and
starts this module under ``scripts/netns-run``. Skipped where rclpy or the built interfaces are
missing; fails loudly if any network interface but ``lo`` is visible (``conftest.py``).
"""

import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("pacer_plus.msg")
pytest.importorskip("tf2_msgs.msg")

from builtin_interfaces.msg import Duration  # noqa: E402
from harness import Harness  # noqa: E402
from messages import path_msg  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from pacer_plus import msg as pmsg  # noqa: E402
from pacer_plus import srv as psrv  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from pacer_plus_core import conventions as cv  # noqa: E402

POLICY = Path(__file__).resolve().parents[2] / "pacer_plus_core" / "policy" / "data" / "pedestrian.safetensors"


def _wave(names=("R_Shoulder_y", "R_Elbow_y"), n=2):
    msg = JointTrajectory(joint_names=list(names))
    for k in range(10):
        msg.points.append(JointTrajectoryPoint(positions=[0.5 * np.sin(k)] * n,
                                               time_from_start=Duration(sec=0, nanosec=k * 100_000_000)))  # fmt: skip
    return msg


def test_path_and_motion_for_a_new_pedestrian(harness):
    h = harness
    js = h.listen(JointState, "/pedestrians/alice/joint_states")
    tf = h.listen(TFMessage, "/tf")
    markers = h.listen(MarkerArray, "/pedestrians/markers")
    path_pub = h.probe.create_publisher(PathMsg, "/pedestrians/alice/path", 10)
    motion_pub = h.probe.create_publisher(JointTrajectory, "/pedestrians/alice/motion", 10)
    t0 = time.monotonic()
    assert h.spin_until(lambda: "alice" in h.node._subs, 2.0)  # the node discovered the new topic
    path_pub.publish(path_msg([(0, 0), (5, 0)]))
    assert h.spin_until(lambda: "alice" in h.node.sim.pedestrians, 2.0)
    motion_pub.publish(_wave())
    assert h.spin_until(lambda: js and any(t.child_frame_id == "ped_alice/Pelvis" for m in tf for t in m.transforms)
                        and markers, 2.0)  # fmt: skip
    print(f"first JointState, TF and markers {time.monotonic() - t0:.2f} s after the path was advertised")
    assert time.monotonic() - t0 < 2.0 + 2.0  # discovery + output, each within 2 s
    assert list(js[-1].name) == list(cv.JOINT_NAMES) and len(js[-1].position) == 69
    assert h.spin_until(lambda: h.node.sim.pedestrians["alice"].parts == ("R_Shoulder", "R_Elbow"), 1.0)
    assert not h.warnings


def test_command_and_services_spawn_and_remove(harness):
    h = harness
    states = h.listen(pmsg.PedestrianStateArray, "/pedestrians/states")
    cmd_pub = h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 10)
    cmd = pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id="bob", path=path_msg([(0, 2), (4, 2)]),
                                 content="wave_right", parts="right_arm", mode="kinematic")  # fmt: skip
    h.spin_until(lambda: cmd_pub.get_subscription_count() > 0, 2.0)
    cmd_pub.publish(cmd)
    assert h.spin_until(lambda: states and [p.id for p in states[-1].pedestrians] == ["bob"], 2.0)
    assert states[-1].pedestrians[0].mode == pmsg.PedestrianState.MODE_KINEMATIC
    cmd_pub.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.REMOVE, id="bob"))
    n = len(states)
    assert h.spin_until(lambda: len(states) > n + 2 and not states[-1].pedestrians, 2.0)

    spawn = h.probe.create_client(psrv.SpawnPedestrian, "/pedestrians/spawn")
    remove = h.probe.create_client(psrv.RemovePedestrian, "/pedestrians/remove")
    assert spawn.wait_for_service(timeout_sec=2.0) and remove.wait_for_service(timeout_sec=2.0)
    fut = spawn.call_async(psrv.SpawnPedestrian.Request(command=pmsg.PedestrianCommand(
        id="carl", path=path_msg([(1, 1), (1, 6)]), height=1.9, mass=90.0, sex="male")))  # fmt: skip
    assert h.spin_until(fut.done, 5.0) and fut.result().success, fut.result()
    assert h.spin_until(lambda: "carl" in h.node.sim.pedestrians, 2.0)  # planned off the loop: there once planned
    assert h.node.sim.pedestrians["carl"].body.height == 1.9
    fut = remove.call_async(psrv.RemovePedestrian.Request(id="carl"))
    assert h.spin_until(fut.done, 2.0) and fut.result().success and "carl" not in h.node.sim.pedestrians
    fut = remove.call_async(psrv.RemovePedestrian.Request(id="nobody"))
    assert h.spin_until(fut.done, 2.0) and not fut.result().success


@pytest.mark.parametrize("harness", [{"frame_id": "world", "topic_prefix": "/peds", "default_speed": 0.6}],
                         indirect=True)  # fmt: skip
def test_parameters_take_effect(harness):
    h = harness
    tf = h.listen(TFMessage, "/tf")
    js = h.listen(JointState, "/peds/dora/joint_states")
    pub = h.probe.create_publisher(PathMsg, "/peds/dora/path", 10)
    assert h.spin_until(lambda: "dora" in h.node._subs, 2.0)
    pub.publish(path_msg([(0, 0), (6, 0)], frame="world"))
    assert h.spin_until(lambda: js and tf, 2.0)
    assert all(t.header.frame_id == "world" for t in tf[-1].transforms)
    assert h.spin_until(lambda: "dora" in h.node.sim.pedestrians, 2.0)
    assert h.node.sim.pedestrians["dora"].trajectory.duration == pytest.approx(10.0)  # 6 m at 0.6 m/s
    ok = h.node.set_parameters([Parameter("rate", value=20.0)])[0]
    bad = h.node.set_parameters([Parameter("default_mode", value="flying")])[0]
    fixed = h.node.set_parameters([Parameter("frame_id", value="odom")])[0]
    assert ok.successful and not bad.successful and not fixed.successful


def test_malformed_messages_are_rejected_and_the_node_keeps_running(harness):
    h = harness
    pub = h.probe.create_publisher(PathMsg, "/pedestrians/eve/path", 10)
    motion = h.probe.create_publisher(JointTrajectory, "/pedestrians/eve/motion", 10)
    assert h.spin_until(lambda: "eve" in h.node._subs, 2.0)
    pub.publish(path_msg([]))  # empty
    pub.publish(path_msg([(0, 0), (float("nan"), 1)]))  # NaN
    pub.publish(path_msg([(0, 0), (1, 0)], frame="odom"))  # unknown frame
    assert h.spin_until(lambda: len(h.warnings) >= 3, 2.0), h.warnings
    assert "eve" not in h.node.sim.pedestrians
    pub.publish(path_msg([(0, 0), (3, 0)]))
    assert h.spin_until(lambda: "eve" in h.node.sim.pedestrians, 2.0)
    motion.publish(_wave(names=("R_Elbow_y", "Tail_x")))  # unknown joint
    motion.publish(_wave(n=3))  # 3 positions for 2 joints
    assert h.spin_until(lambda: len(h.warnings) >= 5, 2.0), h.warnings
    text = "\n".join(h.warnings)
    for needle in ("empty", "NaN", "unknown frame", "unknown joint", "3 positions for 2"):
        assert needle in text
    ticks = h.node.sim.tick
    assert h.spin_until(lambda: h.node.sim.tick > ticks + 10, 2.0)  # still stepping


def _rate_with_20(h) -> tuple[float, float]:
    js = h.listen(JointState, "/pedestrians/p0/joint_states", depth=200)
    cmd_pub = h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 50)
    h.spin_until(lambda: cmd_pub.get_subscription_count() > 0, 2.0)
    for i in range(20):
        cmd_pub.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id=f"p{i}",
                                               path=path_msg([(0, i), (30, i)])))  # fmt: skip
    ok = h.spin_until(lambda: len(h.node.sim.pedestrians) == 20 and js, 10.0)
    assert ok, (len(h.node.sim.pedestrians), len(js), h.node.tick_times[-5:])
    n0, t0 = len(js), time.monotonic()
    h.spin_until(lambda: False, 3.0)
    rate = (len(js) - n0) / (time.monotonic() - t0)
    return rate, 1000 * float(np.mean(h.node.tick_times[-60:]))


@pytest.mark.parametrize("harness", [{"default_mode": "kinematic"}], indirect=True)
def test_rate_with_20_pedestrians(harness):
    rate, tick_ms = _rate_with_20(harness)
    print(f"20 kinematic pedestrians: {rate:.1f} Hz JointState, {tick_ms:.1f} ms per tick")
    assert rate >= 27.0, (rate, tick_ms)


def test_a_late_tick_runs_the_frames_it_missed(harness):
    """The executor held up for 0.2 s (as a burst of input or a descheduled process does): the next
    callback steps and publishes the frames that fell due meanwhile, so the simulation clock keeps
    pace with the wall clock and no frame is lost; held up past ``MAX_CATCH_UP`` frames, the rest
    are skipped and counted rather than run back to back."""
    from pacer_plus_ros.pedestrian_node import MAX_CATCH_UP

    h = harness
    js = h.listen(JointState, "/pedestrians/walker/joint_states", depth=100)
    cmd = h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 10)
    assert h.spin_until(lambda: cmd.get_subscription_count() > 0, 5.0)
    spawn = pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id="walker", path=path_msg([(0, 0), (8, 0)]))
    cmd.publish(spawn)
    assert h.spin_until(lambda: len(js) > 3, 10.0)
    h.spin_until(lambda: False, 0.3)
    t0, tick0, n0, skipped0 = time.monotonic(), h.node.sim.tick, len(js), h.node.frames_skipped
    h.spin_until(lambda: False, 0.5)
    time.sleep(0.2)  # 6 frames fall due while nothing spins
    h.spin_until(lambda: False, 0.5)
    wall = time.monotonic() - t0
    frames = h.node.sim.tick - tick0
    assert abs(frames - 30 * wall) <= 2, (frames, wall)  # the clock kept pace
    assert h.spin_until(lambda: len(js) - n0 >= frames, 1.0), (len(js) - n0, frames)  # every frame published
    assert h.node.frames_skipped == skipped0
    time.sleep((MAX_CATCH_UP + 6) / 30)  # far behind: the frames past MAX_CATCH_UP are skipped
    h.spin_until(lambda: False, 0.2)
    assert h.node.frames_skipped - skipped0 >= 5, h.node.frames_skipped - skipped0


@pytest.mark.slow  # a timing check on a loaded 2-core machine is flaky; measured alone: 30.5 Hz, 13.7 ms
@pytest.mark.skipif(not POLICY.is_file(), reason="no policy file")
@pytest.mark.parametrize("harness", [{"policy": str(POLICY), "default_mode": "physics"}], indirect=True)
def test_rate_with_20_physics_pedestrians(harness):
    rate, tick_ms = _rate_with_20(harness)
    print(f"20 physics pedestrians: {rate:.1f} Hz JointState, {tick_ms:.1f} ms per tick")
    assert all(s.mode.value == "physics" for s in harness.node.sim.states())
    assert rate >= 27.0, (rate, tick_ms)


def test_type_hashes_match_rosbags(harness):
    from pacer_plus_core.recording.bag import typestore

    h = harness
    pub = h.probe.create_publisher(PathMsg, "/pedestrians/fay/path", 10)
    assert h.spin_until(lambda: "fay" in h.node._subs, 2.0)
    pub.publish(path_msg([(0, 0), (2, 0)]))
    assert h.spin_until(lambda: "fay" in h.node._ped_pubs, 2.0)
    store = typestore()
    for topic, msgtype in [("/pedestrians/fay/joint_states", "sensor_msgs/msg/JointState"),
                           ("/tf", "tf2_msgs/msg/TFMessage"),
                           ("/pedestrians/states", "pacer_plus/msg/PedestrianStateArray"),
                           ("/pedestrians/markers", "visualization_msgs/msg/MarkerArray")]:  # fmt: skip
        infos = h.node.get_publishers_info_by_topic(topic)
        assert infos, topic
        assert str(infos[0].topic_type_hash) == store.hash_rihs01(msgtype), topic


def test_recording_and_clean_shutdown_close_the_bag(tmp_path):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    h = Harness(record=True, bag_path=str(bag))
    try:
        pub = h.probe.create_publisher(PathMsg, "/pedestrians/gus/path", 10)
        assert h.spin_until(lambda: "gus" in h.node._subs, 2.0)
        pub.publish(path_msg([(0, 0), (3, 0)]))
        assert h.spin_until(lambda: h.node.recorder.counts.get("/pedestrians/gus/joint_states", 0) >= 20, 3.0)
    finally:
        h.close()  # destroy_node closes the bag
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/pedestrians/gus/joint_states"] >= 20 and counts["/pedestrians/gus/robot_description"] == 1


@pytest.fixture(scope="module")
def town(tmp_path_factory):
    pytest.importorskip("libsumo")
    from pacer_plus_core.sumo.town import make_town

    return make_town(tmp_path_factory.mktemp("town"), seed=42)


@pytest.mark.skipif(not POLICY.is_file(), reason="no policy file")
def test_sumo_co_simulation_mode(town):
    """``sumo_config``: SUMO traffic as /sumo/markers, SUMO pedestrians taken over and published like
    any other, a pedestrian spawned from ROS mirrored into SUMO at its pelvis position; SUMO closing
    mid-run is logged and the pedestrians go on."""
    h = Harness(policy=str(POLICY), sumo_config=str(town), sumo_physics_radius=90.0, sumo_kinematic_radius=0.0)
    try:
        b = h.node.bridge
        assert b is not None and h.node.sim is b.sim
        sumo_markers = h.listen(MarkerArray, "/sumo/markers")
        lane = np.array(b.net.getEdge("B0B1").getLanes()[0].getShape())  # its sidewalk
        a, c = lane[0] + 0.3 * (lane[-1] - lane[0]), lane[0] + 0.5 * (lane[-1] - lane[0])
        js = h.listen(JointState, "/pedestrians/bob/joint_states")
        pub = h.probe.create_publisher(PathMsg, "/pedestrians/bob/path", 10)
        assert h.spin_until(lambda: "bob" in h.node._subs, 3.0)
        pub.publish(path_msg([tuple(a - b.offset), tuple(c - b.offset)]))
        assert h.spin_until(lambda: "bob" in h.node.sim.pedestrians and js, 5.0)
        assert b.owned.get("ros_bob") == "bob"
        # SUMO pedestrians are taken over after 3 s of walking in SUMO, then published like any other
        assert h.spin_until(lambda: any(p.startswith("sumo_") for p in h.node._ped_pubs), 30.0), b.owned
        ns = {m.ns for arr in sumo_markers for m in arr.markers}
        assert {"sumo_vehicles", "sumo_persons"} <= ns, ns
        assert h.spin_until(lambda: "ros_bob" in b.ls.person.getIDList(), 3.0)
        h.spin_until(lambda: len(b.stats.position_errors) >= 3, 5.0)  # a few SUMO steps with bodies in it
        # where SUMO put each body right after each SUMO step versus the pelvis pushed (bob included)
        assert b.stats.errors == [] and len(b.stats.position_errors) >= 3 and max(b.stats.position_errors) <= 0.05
        b.ls.close()  # SUMO goes away
        t0, n0 = h.node.sim.time, len(js)
        assert h.spin_until(lambda: h.node.sim.time > t0 + 1.0, 10.0)
        assert not b.running and b.stats.errors and len(js) > n0  # logged; bob keeps walking
    finally:
        h.close()
