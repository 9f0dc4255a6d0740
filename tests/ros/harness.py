"""The node under test beside a probe node, in their own rclpy context (the ``harness`` fixture's)."""

import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from pacer_plus_ros.pedestrian_node import PedestrianNode


class Harness:
    """The node under test, a probe node and one executor, in their own rclpy context."""

    def __init__(self, **params) -> None:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        overrides = [Parameter(k, value=v) for k, v in {"policy": "none", **params}.items()]
        self.node = PedestrianNode(context=self.ctx, parameter_overrides=overrides)
        self.warnings: list[str] = []
        warn = self.node._warn
        self.node._warn = lambda text: (self.warnings.append(text), warn(text))
        self.probe = rclpy.create_node("probe", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(self.probe)
        self.got: dict[str, list] = {}

    def listen(self, msg_type, topic: str, depth: int = 50) -> list:
        box = self.got.setdefault(topic, [])
        self.probe.create_subscription(msg_type, topic, box.append, depth)
        return box

    def spin_until(self, pred, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)
            if pred():
                return True
        return bool(pred())

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        rclpy.shutdown(context=self.ctx)
