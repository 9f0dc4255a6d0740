"""Two node processes as shards of one street (parameter ``shard``; ``pedestrian_shards.launch.py``).

Real rclpy in the loopback-only namespace (``scripts/ros-ci-test``); the nodes run as their own
processes, the client here.
"""

import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("pacer_plus.msg")

from messages import path_msg  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from pacer_plus import msg as pmsg  # noqa: E402
from pacer_plus import srv as psrv  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from pacer_plus_ros.params import Shard  # noqa: E402


def _node(k: int, n: int, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "pacer_plus_ros.pedestrian_node", "--ros-args", "-r", f"__node:=pedestrian_node_{k}",
           "-p", f"shard:={k}/{n}", "-p", "policy:=none", "-p", "default_mode:=kinematic", *extra]  # fmt: skip
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def test_two_shards_split_the_pedestrians_of_one_street():
    """Spawns through shard 0's service and a new path topic reach the owning shard only: every
    pedestrian has exactly one JointState publisher, each shard's state array holds its own
    pedestrians, and a removal through shard 0 stops another shard's pedestrian."""
    shard = Shard(0, 2)
    ids = [f"s{i}" for i in range(8)]
    assert {shard.owner(p) for p in ids} == {0, 1}  # both shards get some
    nodes = [_node(k, 2) for k in range(2)]
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    client = rclpy.create_node("shard_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(client)

    def spin_until(cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            ex.spin_once(timeout_sec=0.02)
        return cond()

    got: dict[str, int] = {p: 0 for p in [*ids, "fresh"]}
    subs = [client.create_subscription(JointState, f"/pedestrians/{p}/joint_states",
                                       lambda m, p=p: got.__setitem__(p, got[p] + 1), 50) for p in got]  # fmt: skip
    arrays: list[list[str]] = []
    subs.append(client.create_subscription(pmsg.PedestrianStateArray, "/pedestrians/states",
                                           lambda m: arrays.append([s.id for s in m.pedestrians]), 100))  # fmt: skip
    try:
        spawn = client.create_client(psrv.SpawnPedestrian, "/pedestrians/spawn")
        remove = client.create_client(psrv.RemovePedestrian, "/pedestrians/remove")
        assert spawn.wait_for_service(timeout_sec=60.0) and remove.wait_for_service(timeout_sec=10.0)
        shard1 = "/pedestrians/command"
        assert spin_until(lambda: client.count_subscribers(shard1) >= 2, 30.0), "shard 1 never listened"
        for i, pid in enumerate(ids):
            fut = spawn.call_async(psrv.SpawnPedestrian.Request(command=pmsg.PedestrianCommand(
                id=pid, path=path_msg([(0, i), (20, i)]))))  # fmt: skip
            assert spin_until(fut.done, 5.0) and fut.result().success, fut.result()
            assert f"shard {shard.owner(pid)}" in fut.result().message or shard.owner(pid) == 0
        bad = spawn.call_async(psrv.SpawnPedestrian.Request(command=pmsg.PedestrianCommand(id="bad id")))
        assert spin_until(bad.done, 5.0) and not bad.result().success  # refused by shard 0, whoever owns it
        path_pub = client.create_publisher(PathMsg, "/pedestrians/fresh/path", 10)
        assert spin_until(lambda: path_pub.get_subscription_count() > 0, 10.0)  # its shard discovered the topic
        spin_until(lambda: False, 0.5)
        assert path_pub.get_subscription_count() == 1  # the owner alone
        path_pub.publish(path_msg([(0, 9), (20, 9)]))
        assert spin_until(lambda: all(got[p] > 5 for p in got), 20.0), got
        for p in got:  # one shard publishes each pedestrian
            assert client.count_publishers(f"/pedestrians/{p}/joint_states") == 1, p
        arrays.clear()
        spin_until(lambda: False, 1.0)
        owned = {k: {p for p in got if shard.owner(p) == k} for k in (0, 1)}
        assert {p for a in arrays for p in a} == set(got)
        assert all(set(a) in (owned[0], owned[1]) for a in arrays), arrays[:4]  # each array is one shard's
        gone = [next(p for p in ids if shard.owner(p) == k) for k in (0, 1)]
        for pid in gone:
            fut = remove.call_async(psrv.RemovePedestrian.Request(id=pid))
            assert spin_until(fut.done, 5.0) and fut.result().success, fut.result()
        spin_until(lambda: False, 1.0)
        before = {p: got[p] for p in gone}
        spin_until(lambda: False, 1.0)
        assert {p: got[p] for p in gone} == before  # both stopped publishing
        assert all(n.poll() is None for n in nodes)  # both still running
    finally:
        for n in nodes:
            n.terminate()
        for n in nodes:
            n.wait(timeout=30)
        ex.shutdown()
        client.destroy_node()
        rclpy.shutdown(context=ctx)


def test_a_bad_shard_parameter_stops_the_node_in_one_line():
    node = subprocess.run([sys.executable, "-m", "pacer_plus_ros.pedestrian_node", "--ros-args", "-p", "shard:=2/2",
                           "-p", "policy:=none"], capture_output=True, text=True, timeout=120)  # fmt: skip
    assert node.returncode == 2
    assert node.stderr.strip().splitlines()[-1].startswith("pedestrian_node: shard: '2/2'"), node.stderr
    assert "Traceback" not in node.stderr
