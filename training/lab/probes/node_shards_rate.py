"""JointState rate of P physics pedestrians in one node against N shard nodes (issue 34's scale-out).

Inside the loopback-only namespace with the ROS environment of ``scripts/ros-ci-test``::

    scripts/ros-ci-build && V=$(cat build-ros/venv-path) I=$PWD/build-ros/install S=lib/python3.11/site-packages \\
    AMENT_PREFIX_PATH=$I/pacer_plus:$I/tf2_msgs:$V PYTHONPATH=$PWD:$I/pacer_plus/$S:$I/tf2_msgs/$S:$PWD/tests/ros \\
    LD_LIBRARY_PATH=$I/pacer_plus/lib:$I/tf2_msgs/lib scripts/netns-run $V/bin/python \\
    training/lab/probes/node_shards_rate.py PEDESTRIANS SHARDS [SECONDS]

Prints one JSON line: per-pedestrian JointState rate (mean, lowest), the slowest whole second of
the slowest pedestrian, and the shard count.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import rclpy
from messages import path_msg
from pacer_plus import msg as pmsg
from pacer_plus import srv as psrv
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState


def main(pedestrians: int, shards: int, seconds: float = 10.0) -> None:
    nodes = [subprocess.Popen([sys.executable, "-m", "pacer_plus_ros.pedestrian_node", "--ros-args", "-r",
                               f"__node:=pedestrian_node_{k}", "-p", f"shard:={k}/{shards}", "-p",
                               "default_mode:=physics", "-p", "terrain:=flat"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for k in range(shards)]  # fmt: skip
    rclpy.init()
    client = rclpy.create_node("shard_rate_client")
    ex = SingleThreadedExecutor()
    ex.add_node(client)
    ids = [f"w{i}" for i in range(pedestrians)]
    arrivals: dict[str, list[float]] = {p: [] for p in ids}
    subs = [client.create_subscription(JointState, f"/pedestrians/{p}/joint_states",
                                       lambda m, p=p: arrivals[p].append(time.monotonic()), 100) for p in ids]  # fmt: skip
    try:
        spawn = client.create_client(psrv.SpawnPedestrian, "/pedestrians/spawn")
        assert spawn.wait_for_service(timeout_sec=120.0)
        end = time.monotonic() + 30.0
        while client.count_subscribers("/pedestrians/command") < shards and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        for i, pid in enumerate(ids):
            fut = spawn.call_async(psrv.SpawnPedestrian.Request(command=pmsg.PedestrianCommand(
                id=pid, mode="physics", path=path_msg([(0, 1.5 * i), (60, 1.5 * i)]))))  # fmt: skip
            while not fut.done():
                ex.spin_once(timeout_sec=0.02)
        end = time.monotonic() + 30.0
        while not all(arrivals.values()) and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
        for a in arrivals.values():
            a.clear()
        t0 = time.monotonic()
        while time.monotonic() < t0 + seconds:
            ex.spin_once(timeout_sec=0.005)
        rates = [len(a) / seconds for a in arrivals.values()]
        worst = min(int(np.bincount((np.array(a) - t0).astype(int), minlength=int(seconds))[1:-1].min())
                    for a in arrivals.values())  # fmt: skip
        print(json.dumps({"pedestrians": pedestrians, "shards": shards, "rate_mean_hz": round(float(np.mean(rates)), 1),
                          "rate_lowest_hz": round(min(rates), 1), "slowest_second_hz": worst}))  # fmt: skip
    finally:
        for n in nodes:
            n.terminate()
        for n in nodes:
            n.wait(timeout=30)
        del subs
        client.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]) if len(sys.argv) > 3 else 10.0)
