"""An independent rclpy client (its own process) that publishes pedestrians' paths, for the node's load tests.

    python tests/ros/path_client.py MODE SECONDS [PEDESTRIANS]

``MODE``: ``same`` (each pedestrian's path re-published unchanged at 10 Hz, as ROS planners do),
``changing`` (a new path for each at 10 Hz), ``flood`` (one pedestrian's path topic at 1 kHz, a new
path each time), ``motion`` (new motion content, a ``JointTrajectory``, for each at 10 Hz),
``commands`` (an UPDATE command with a new path and new content for each at 10 Hz). Prints one
JSON line: the messages published and the rate achieved.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from messages import path_msg, wave_msg  # beside this script
from nav_msgs.msg import Path
from pacer_plus.msg import PedestrianCommand
from trajectory_msgs.msg import JointTrajectory


def main(mode: str, seconds: float, pedestrians: int = 20) -> None:
    rclpy.init()
    node = rclpy.create_node("path_client")
    ids = ["p0"] if mode == "flood" else [f"p{i}" for i in range(pedestrians)]
    if mode == "motion":
        pubs = {pid: node.create_publisher(JointTrajectory, f"/pedestrians/{pid}/motion", 10) for pid in ids}
    elif mode == "commands":
        cmd = node.create_publisher(PedestrianCommand, "/pedestrians/command", 100)
        pubs = dict.fromkeys(ids, cmd)
    else:
        pubs = {pid: node.create_publisher(Path, f"/pedestrians/{pid}/path", 10) for pid in ids}
    end = time.monotonic() + 10.0
    while time.monotonic() < end and not all(p.get_subscription_count() for p in pubs.values()):
        time.sleep(0.05)  # wait until the node subscribes
    period = 0.001 if mode == "flood" else 0.1
    sent, k = 0, 0
    start = time.monotonic()
    print(json.dumps({"ready": True}), flush=True)
    while time.monotonic() - start < seconds:
        k += 1
        for i, pid in enumerate(ids):
            shift = 0.0 if mode == "same" else 0.01 * (k % 50)
            if mode == "motion":
                pubs[pid].publish(wave_msg(0.3 + 0.01 * (k % 50)))
            elif mode == "commands":
                pubs[pid].publish(PedestrianCommand(action=PedestrianCommand.UPDATE, id=pid, content="wave_right"
                                                    if k % 2 else "wave_left",
                                                    path=path_msg([(0.0, i + shift), (30.0, i + shift)])))  # fmt: skip
            else:
                pubs[pid].publish(path_msg([(0.0, i + shift), (30.0, i + shift)]))
            sent += 1
        next_at = start + k * period
        time.sleep(max(0.0, next_at - time.monotonic()))
    wall = time.monotonic() - start
    print(json.dumps({"mode": mode, "sent": sent, "rate_hz": round(sent / wall, 1)}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), int(sys.argv[3]) if len(sys.argv) > 3 else 20)
