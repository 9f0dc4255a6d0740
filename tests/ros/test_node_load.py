"""The node under generated input and under independent clients that re-publish and flood paths.

Like ``test_node.py``: real rclpy inside a loopback-only network namespace (``scripts/ros-ci-test``).
The clients of the rate tests run in their own process (``path_client.py``), as a planner beside
the node would.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("pacer_plus.msg")

from messages import path_msg  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from pacer_plus import msg as pmsg  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from pacer_plus_core.reliability.channels import ros_inputs  # noqa: E402

CLIENT = Path(__file__).with_name("path_client.py")
TYPES = {"nav_msgs/msg/Path": PathMsg, "trajectory_msgs/msg/JointTrajectory": JointTrajectory,
         "pacer_plus/msg/PedestrianCommand": pmsg.PedestrianCommand}  # fmt: skip


def _live_inputs(h, count: int) -> dict:
    """``count`` generated inputs published to the live node; returns what came of them."""
    inputs = ros_inputs(count, seed=1)
    assert len(inputs) == count
    pubs = {"ros_path": h.probe.create_publisher(PathMsg, "/pedestrians/fz/path", 1000),
            "ros_joint_trajectory": h.probe.create_publisher(JointTrajectory, "/pedestrians/fz/motion", 1000),
            "ros_command": h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 1000)}  # fmt: skip
    assert h.spin_until(lambda: "fz" in h.node._subs and all(p.get_subscription_count() for p in pubs.values()), 5.0)
    pubs["ros_path"].publish(path_msg([(0, 0), (6, 0)]))  # a pedestrian for the motion inputs to land on
    assert h.spin_until(lambda: "fz" in h.node.sim.pedestrians, 5.0)
    received = {"n": 0}
    for cb_name in ("_on_path", "_on_motion", "_on_command"):  # the subscriptions look these up at each message
        cb = getattr(h.node, cb_name)
        setattr(h.node, cb_name, lambda *a, _cb=cb: (received.__setitem__("n", received["n"] + 1), _cb(*a)))
    w0, ticks0 = len(h.warnings), h.node.sim.tick
    for k, (chan, msgtype, cdr, _ok) in enumerate(inputs):
        pubs[chan].publish(deserialize_message(cdr, TYPES[msgtype]))  # the client's own message classes
        # one at a time: the node keeps the last 10 per topic, as ROS subscribers commonly do
        h.spin_until(lambda k=k: received["n"] > k, 2.0)
    h.spin_until(lambda: False, 0.5)
    msgs = [deserialize_message(cdr, TYPES[t]) for _, t, cdr, _ in inputs]
    # a REMOVE command reads only its id (the node ignores the rest, which the conversion layer checks)
    must_warn = sum(not ok and not (c == "ros_command" and m.action == pmsg.PedestrianCommand.REMOVE)
                    for (c, _, _, ok), m in zip(inputs, msgs, strict=True))  # fmt: skip
    return {"inputs": count, "received": received["n"], "must_warn": must_warn,
            "warnings": h.warnings[w0:], "ticks": h.node.sim.tick - ticks0}


def test_the_live_node_takes_generated_inputs_and_keeps_running(harness):
    """500 generated inputs (paths, joint trajectories, commands: valid, boundary, hostile) through the
    node's own subscriptions: none crashes it, every one the conversion layer rejects is warned about
    in one line naming the problem, and every pedestrian left has finite states."""
    h = harness
    got = _live_inputs(h, 500)
    print(f"live node: {got['received']} of {got['inputs']} inputs received, {len(got['warnings'])} warnings, "
          f"{got['must_warn']} rejected by the conversion layer, {got['ticks']} ticks meanwhile")  # fmt: skip
    assert got["received"] == got["inputs"]  # reliable QoS with room for all: none dropped on the way
    assert len(got["warnings"]) >= got["must_warn"]
    assert all("\n" not in w for w in got["warnings"]), [w for w in got["warnings"] if "\n" in w][:3]
    assert got["ticks"] > 0
    ticks = h.node.sim.tick
    assert h.spin_until(lambda: h.node.sim.tick > ticks + 10, 3.0)  # still stepping
    for s in h.node.sim.states():
        assert np.all(np.isfinite(s.pos)) and np.all(np.isfinite(s.hinge))


def _rate_under_client(h, mode: str, seconds: float = 8.0) -> dict:
    """JointState rate of p0 (per second, over the client's run) while an independent client publishes paths."""
    js = h.listen(JointState, "/pedestrians/p0/joint_states", depth=500)
    cmd_pub = h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 50)
    h.spin_until(lambda: cmd_pub.get_subscription_count() > 0, 3.0)
    for i in range(20):
        cmd_pub.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id=f"p{i}",
                                               path=path_msg([(0, i), (30, i)])))  # fmt: skip
    assert h.spin_until(lambda: len(h.node.sim.pedestrians) == 20 and js, 15.0)
    client = subprocess.Popen([sys.executable, str(CLIENT), mode, str(seconds)], stdout=subprocess.PIPE, text=True)
    try:
        assert json.loads(client.stdout.readline()).get("ready")  # subscribed: the client publishes from now on
        end = time.monotonic() + seconds
        h.spin_until(lambda: False, 1.0)  # frames queued while this process waited for the client are drained first
        arrivals: list[float] = []
        n = len(js)
        while time.monotonic() < end:
            h.ex.spin_once(timeout_sec=0.005)
            if len(js) > n:
                arrivals += [time.monotonic()] * (len(js) - n)
                n = len(js)
        out = json.loads(client.stdout.readline())
    finally:
        client.wait(timeout=30)
    a = np.array(arrivals) - arrivals[0]
    per_second = np.bincount(a.astype(int))[1 : int(a[-1])]  # whole seconds, not the first or the partial last
    h.spin_until(lambda: False, 1.0)
    ticks = np.array(h.node.tick_times) * 1e3
    return {**out, "min_rate_hz": int(per_second.min()), "mean_rate_hz": round(len(a) / a[-1], 1),
            "per_second": per_second.tolist(), "frames_skipped": h.node.frames_skipped,
            "pending": len(h.node.sim._pending), "tick_ms_mean": round(float(ticks.mean()), 1),
            "tick_ms_max": round(float(ticks.max()), 1)}  # fmt: skip


@pytest.mark.parametrize("harness", [{"default_mode": "kinematic"}], indirect=True)
@pytest.mark.parametrize("mode", ["same", "changing", "flood", "motion", "commands"])
def test_joint_states_keep_their_rate_while_a_client_republishes_or_floods_paths(harness, mode):
    """20 pedestrians; an independent client re-publishes every path at 10 Hz (unchanged or changing),
    floods one path topic at 1 kHz, or sends every pedestrian new motion content or an UPDATE command
    (a new path and new content) at 10 Hz: the node keeps publishing joint states at its 30 Hz
    (planning runs off the publishing loop, the newest request wins, an unchanged one costs nothing, a
    late frame is caught up). The default suite holds the mean and bounds the worst second loosely: on a shared
    2-core CI machine one second in a run has come to 18–20 Hz; the strict check is the slow test
    below."""
    got = _rate_under_client(harness, mode)
    print(f"client {mode}: {got['sent']} messages at {got['rate_hz']} Hz; JointState {got['mean_rate_hz']} Hz mean, "
          f"{got['min_rate_hz']} Hz in the slowest second; tick {got['tick_ms_mean']} ms mean, "
          f"{got['tick_ms_max']} ms max")  # fmt: skip
    assert got["sent"] > (5000 if mode == "flood" else 1000)
    assert got["mean_rate_hz"] >= 28, got
    assert got["min_rate_hz"] >= 15, got  # no stall of half a second


@pytest.mark.slow  # a per-second timing check (issue 37: >= 29 Hz); run it on a quiet machine
@pytest.mark.parametrize("harness", [{"default_mode": "kinematic"}], indirect=True)
@pytest.mark.parametrize("mode", ["same", "changing", "flood", "motion", "commands"])
def test_joint_states_keep_30_hz_in_every_second_under_a_client(harness, mode):
    got = _rate_under_client(harness, mode)
    print(f"client {mode}: JointState {got['mean_rate_hz']} Hz mean, {got['min_rate_hz']} Hz in the slowest second")
    assert got["min_rate_hz"] >= 29, got


def test_a_new_pedestrians_first_joint_state_comes_within_3_s():
    """The node started as its own process with the shipped policy; a client spawns a physics pedestrian
    once the node listens. Its first ``JointState`` comes ≤ 3 s after the spawn (the plan is made off the
    publishing loop); the time from the process start is printed beside it."""
    t_start = time.monotonic()
    cmd = [sys.executable, "-m", "pacer_plus_ros.pedestrian_node", "--ros-args", "-p", "default_mode:=physics"]
    node = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    client = rclpy.create_node("first_joint_state_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(client)
    got: list[float] = []
    client.create_subscription(JointState, "/pedestrians/newbie/joint_states", lambda m: got.append(time.monotonic()),
                               10)  # fmt: skip
    pub = client.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 10)
    try:
        end = time.monotonic() + 60.0
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        t_ready = time.monotonic()
        assert pub.get_subscription_count() > 0, "the node never subscribed to /pedestrians/command"
        pub.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id="newbie", mode="physics",
                                           path=path_msg([(0, 0), (8, 0)])))  # fmt: skip
        t_spawn = time.monotonic()
        while not got and time.monotonic() < t_spawn + 20.0:
            ex.spin_once(timeout_sec=0.02)
        assert got, "no JointState within 20 s of the spawn"
        print(f"node listening {t_ready - t_start:.2f} s after its start; first JointState {got[0] - t_spawn:.2f} s "
              f"after the spawn ({got[0] - t_start:.2f} s after the start)")  # fmt: skip
        assert got[0] - t_spawn <= 3.0
    finally:
        node.terminate()
        node.wait(timeout=30)
        ex.shutdown()
        client.destroy_node()
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("cycles", [60, pytest.param(1000, marks=pytest.mark.slow)])
def test_spawns_and_removes_through_the_node_leave_nothing_behind(harness, cycles):
    """``cycles`` pedestrians spawned and removed in a row through the command topic (each a new id,
    every third re-pathed through its path topic while it lives): afterwards the node holds no
    pedestrian, no per-pedestrian publisher or subscription, and no more threads or file handles
    than after the first cycle."""
    import os
    import threading

    h = harness
    cmd = h.probe.create_publisher(pmsg.PedestrianCommand, "/pedestrians/command", 100)
    assert h.spin_until(lambda: cmd.get_subscription_count() > 0, 5.0)

    def cycle(k: int) -> None:
        pid = f"c{k}"
        cmd.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.SPAWN, id=pid, mode="kinematic",
                                           path=path_msg([(0, k % 5), (3, k % 5)])))  # fmt: skip
        assert h.spin_until(lambda: pid in h.node.sim.pedestrians, 5.0), pid
        if k % 3 == 0:
            h.node._on_path(pid, path_msg([(0, 1 + k % 5), (3, 1 + k % 5)]))  # what its path topic calls
        h.spin_until(lambda: False, 0.02)
        cmd.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.REMOVE, id=pid))
        assert h.spin_until(lambda: pid not in h.node.sim.pedestrians, 5.0), pid

    cycle(0)
    entities = (len(list(h.node.publishers)), len(list(h.node.subscriptions)))
    threads, fds = threading.active_count(), len(os.listdir("/proc/self/fd"))
    t0 = time.monotonic()
    for k in range(1, cycles):
        cycle(k)
    h.spin_until(lambda: False, 0.5)
    got = {"pedestrians": len(h.node.sim.pedestrians), "publishers": len(list(h.node.publishers)) - entities[0],
           "subscriptions": len(list(h.node.subscriptions)) - entities[1], "pending": len(h.node.sim._pending),
           "threads": threading.active_count() - threads, "fds": len(os.listdir("/proc/self/fd")) - fds}  # fmt: skip
    print(f"{cycles} spawn/remove cycles through the node in {time.monotonic() - t0:.1f} s; left over: {got}")
    assert got == {"pedestrians": 0, "publishers": 0, "subscriptions": 0, "pending": 0, "threads": 0, "fds": 0}, got
    assert not h.node._ped_pubs and not h.node._subs and not h.node._last_motion
