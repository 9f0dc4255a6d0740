"""The ``pedestrian_node``: pacer_plus pedestrians on ROS 2 (thin: the logic is ``pacer_plus_core``).

Run: ``ros2 run pacer_plus pedestrian_node`` or ``python -m pacer_plus_ros.pedestrian_node``.

In (``<prefix>`` = parameter ``topic_prefix``, default ``/pedestrians``):
  ``<prefix>/<id>/path`` (``nav_msgs/Path``; a new id spawns a pedestrian), ``<prefix>/<id>/motion``
  (``trajectory_msgs/JointTrajectory``: content, ``joint_names`` = the mask), ``<prefix>/command``
  (``pacer_plus/PedestrianCommand``), services ``<prefix>/spawn`` and ``<prefix>/remove``.
Out, at ``rate`` Hz (30): ``<prefix>/<id>/joint_states``, ``/tf`` (``<frame_id> → ped_<id>/<Body>``),
  ``<prefix>/markers``, ``<prefix>/states`` (``pacer_plus/PedestrianStateArray``), latched
  ``<prefix>/<id>/robot_description`` (URDF) and ``/tf_static``; ``/clock`` when ``publish_clock``.
Malformed input is rejected with a logged warning; the node keeps running.
"""

from __future__ import annotations

import re
import time

import rclpy
import rclpy.executors
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Transform, TransformStamped
from nav_msgs.msg import Path
from pacer_plus import msg as pmsg
from pacer_plus import srv as psrv
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.humanoid.body import BodyParams, Sex
from pacer_plus_core.runtime import Simulation
from pacer_plus_ros.convert import MessageError, command_fields, joint_trajectory_to_clip, path_to_trajectory

PARAMETERS = {
    "policy": ("default", "policy file; 'default' = the shipped one, 'none' = kinematic only"),
    "rate": (30.0, "control and publication rate (Hz); the simulation always advances 1/30 s per tick"),
    "frame_id": ("map", "world frame of paths in and of TF / markers out"),
    "terrain": ("flat", "terrain family (flat, curb, ramp, ...)"),
    "terrain_seed": (0, "seed of the terrain"),
    "default_height": (1.72, "stature of pedestrians spawned from a bare path (m)"),
    "default_mass": (68.0, "mass of pedestrians spawned from a bare path (kg)"),
    "default_sex": ("male", "male or female"),
    "default_speed": (1.3, "walking speed for paths without stamps (m/s)"),
    "default_mode": ("physics", "mode of new pedestrians: physics or kinematic"),
    "topic_prefix": ("/pedestrians", "prefix of every pedestrian topic and service"),
    "publish_body_tf": (True, "TF for every body; false: only <frame_id> -> ped_<id>/Pelvis (robot_state_publisher "
                               "adds the rest from joint_states)"),
    "publish_clock": (False, "publish /clock from the simulation time"),
    "record": (False, "also record everything to a rosbag2/MCAP bag"),
    "bag_path": ("pacer_plus_bag", "bag directory when record is true (must not exist)"),
    "discovery_period": (0.5, "seconds between scans for new <prefix>/<id>/path topics"),
}
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)


class PedestrianNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__("pedestrian_node", **kwargs)
        for name, (default, text) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        self.frame_id = p["frame_id"]
        self._body_tf = bool(p["publish_body_tf"])
        self.prefix = "/" + p["topic_prefix"].strip("/")
        from pacer_plus_core.runtime.session import resolve_policy

        policy = resolve_policy(p["policy"])
        if policy is None:
            self.get_logger().warning("no policy loaded: every pedestrian is KINEMATIC (planner playback, no physics)")
        from pacer_plus_core.terrain import make_terrain

        self.sim = Simulation(make_terrain(p["terrain"], seed=int(p["terrain_seed"])), policy=policy, seed=0)
        self.recorder = None
        if p["record"]:
            from pacer_plus_core.recording import BagRecorder

            self.recorder = BagRecorder(p["bag_path"], frame_id=self.frame_id)
            self.recorder.add_static(0.0)
        from pacer_plus_core.recording.bag import FrameEncoder

        self.encoder = FrameEncoder(self.frame_id, self.prefix, bool(p["publish_body_tf"]))
        self._urdf: dict[BodyParams, str] = {}
        self._ped_pubs: dict[str, tuple] = {}
        self._subs: dict[str, list] = {}
        self.tf_pub = self.create_publisher(TFMessage, "/tf", 100)
        self.tf_static_pub = self.create_publisher(TFMessage, "/tf_static", LATCHED)
        self.marker_pub = self.create_publisher(MarkerArray, f"{self.prefix}/markers", 10)
        self.state_pub = self.create_publisher(pmsg.PedestrianStateArray, f"{self.prefix}/states", 10)
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if p["publish_clock"] else None
        self._out = {"/tf": self.tf_pub, f"{self.prefix}/markers": self.marker_pub,
                     f"{self.prefix}/states": self.state_pub}  # FrameEncoder topic -> publisher; + joint states
        self.create_subscription(pmsg.PedestrianCommand, f"{self.prefix}/command", self._on_command, 100)
        self.create_service(psrv.SpawnPedestrian, f"{self.prefix}/spawn", self._on_spawn)
        self.create_service(psrv.RemovePedestrian, f"{self.prefix}/remove", self._on_remove)
        self._publish_static()
        self.tick_times: list[float] = []
        self.timer = self.create_timer(1.0 / float(p["rate"]), self._tick)
        self.discovery = self.create_timer(float(p["discovery_period"]), self._discover)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._path_re = re.compile(rf"^{re.escape(self.prefix)}/([^/]+)/path$")

    # -- parameters -----------------------------------------------------------------------------
    def _param(self, name: str):
        return self.get_parameter(name).value

    def _on_parameters(self, params) -> SetParametersResult:
        for prm in params:
            if prm.name == "rate":
                if not (isinstance(prm.value, float | int) and 0 < prm.value <= 1000):
                    return SetParametersResult(successful=False, reason="rate must be within (0, 1000] Hz")
                self.timer.cancel()
                self.timer = self.create_timer(1.0 / float(prm.value), self._tick)
            elif prm.name == "default_mode" and prm.value not in ("physics", "kinematic"):
                return SetParametersResult(successful=False, reason="default_mode must be physics or kinematic")
            elif prm.name == "publish_body_tf":
                self._body_tf = bool(prm.value)
            elif prm.name in ("frame_id", "topic_prefix", "terrain", "terrain_seed", "record", "bag_path", "policy"):
                return SetParametersResult(successful=False, reason=f"{prm.name} is fixed at start-up")
        return SetParametersResult(successful=True)

    def _defaults(self) -> dict:
        return {"speed": float(self._param("default_speed")), "height": float(self._param("default_height")),
                "mass": float(self._param("default_mass")), "sex": self._param("default_sex")}  # fmt: skip

    # -- inputs ---------------------------------------------------------------------------------
    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            m = self._path_re.match(topic)
            if m and "nav_msgs/msg/Path" in types and m.group(1) not in self._subs:
                self._subscribe(m.group(1))

    def _subscribe(self, pid: str) -> None:
        if pid in self._subs:
            return
        self._subs[pid] = [
            self.create_subscription(Path, f"{self.prefix}/{pid}/path",
                                     lambda msg, pid=pid: self._on_path(pid, msg), 10),
            self.create_subscription(JointTrajectory, f"{self.prefix}/{pid}/motion",
                                     lambda msg, pid=pid: self._on_motion(pid, msg), 10),
        ]  # fmt: skip

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text)

    def _on_path(self, pid: str, msg) -> None:
        try:
            traj = path_to_trajectory(msg, self.frame_id, float(self._param("default_speed")))
            if pid in self.sim.pedestrians:
                self.sim.update(pid, trajectory=traj)
            else:
                d = self._defaults()
                self._spawn(pid, traj, BodyParams(d["height"], d["mass"], Sex(d["sex"])), None, None, 0.0, None)
        except (MessageError, ValueError, KeyError) as exc:
            self._warn(f"{self.prefix}/{pid}/path rejected: {exc}")

    def _on_motion(self, pid: str, msg) -> None:
        try:
            clip, bodies = joint_trajectory_to_clip(msg)
            if pid not in self.sim.pedestrians:
                raise MessageError(f"no pedestrian {pid!r} yet (publish its path first)")
            self.sim.update(pid, content=clip, parts=bodies)
        except (MessageError, ValueError, KeyError) as exc:
            self._warn(f"{self.prefix}/{pid}/motion rejected: {exc}")

    def _spawn(self, pid, traj, body, content, parts, delay, mode) -> None:
        self.sim.add(pid, traj, body=body, content=content, parts=parts, start_time=self.sim.time + delay,
                     mode=mode or self._param("default_mode"))  # fmt: skip
        self._subscribe(pid)
        if pid not in self._ped_pubs:
            joints = f"{self.prefix}/{pid}/joint_states"
            self._ped_pubs[pid] = (
                self.create_publisher(JointState, joints, 10),
                self.create_publisher(String, f"{self.prefix}/{pid}/robot_description", LATCHED),
            )
            self._out[joints] = self._ped_pubs[pid][0]
        if body not in self._urdf:
            self._urdf[body] = build_humanoid(body.height, body.mass, body.sex).urdf()
        self._ped_pubs[pid][1].publish(String(data=self._urdf[body]))
        if self.recorder is not None:
            self.recorder.add_pedestrian(pid, self.sim.time, self._urdf[body], traj.points)
        self.get_logger().info(f"pedestrian {pid} spawned ({self.sim.mode_of(pid).value})")

    def _apply_command(self, msg) -> str:
        if msg.action == pmsg.PedestrianCommand.REMOVE:
            return self._remove(str(msg.id))
        f = command_fields(msg, self.frame_id, self._defaults())
        pid = f["pid"]
        if msg.action == pmsg.PedestrianCommand.SPAWN:
            if "trajectory" not in f:
                raise MessageError("command: SPAWN needs a path")
            body = BodyParams(f["height"], f["mass"], Sex(f["sex"]))
            self._spawn(pid, f["trajectory"], body, f["content"], f["parts"], f["start_delay"], f["mode"])
            return f"spawned {pid}"
        if msg.action == pmsg.PedestrianCommand.UPDATE:
            if pid not in self.sim.pedestrians:
                raise MessageError(f"command: no pedestrian {pid!r} to update")
            self.sim.update(pid, trajectory=f.get("trajectory"), content=f["content"], parts=f["parts"], mode=f["mode"])
            return f"updated {pid}"
        raise MessageError(f"command: unknown action {msg.action}")

    def _on_command(self, msg) -> None:
        try:
            self._apply_command(msg)
        except (MessageError, ValueError, KeyError) as exc:
            self._warn(f"{self.prefix}/command rejected: {exc}")

    def _on_spawn(self, request, response):
        request.command.action = pmsg.PedestrianCommand.SPAWN
        try:
            response.message, response.success = self._apply_command(request.command), True
        except (MessageError, ValueError, KeyError) as exc:
            response.message, response.success = str(exc), False
            self._warn(f"{self.prefix}/spawn rejected: {exc}")
        return response

    def _on_remove(self, request, response):
        response.message = self._remove(str(request.id))
        response.success = response.message.startswith("removed")
        return response

    def _remove(self, pid: str) -> str:
        if pid not in self.sim.pedestrians:
            return f"no pedestrian {pid!r}"
        self.sim.remove(pid)
        # the topics stay until shutdown; a DELETE marker clears the body in viewers
        marker = Marker(header=Header(frame_id=self.frame_id), ns="pedestrians", id=self.encoder.marker_id(pid),
                        action=Marker.DELETE)  # fmt: skip
        self.marker_pub.publish(MarkerArray(markers=[marker]))
        self.get_logger().info(f"pedestrian {pid} removed")
        return f"removed {pid}"

    # -- outputs --------------------------------------------------------------------------------
    def _stamp(self) -> Time:
        t = self.sim.time
        sec = int(t)
        return Time(sec=sec, nanosec=round((t - sec) * 1e9) % 1_000_000_000)

    def _publish_static(self) -> None:
        tr = TransformStamped(header=Header(frame_id=self.frame_id), child_frame_id="pacer_plus/terrain",
                              transform=Transform(rotation=Quaternion(w=1.0)))  # fmt: skip
        self.tf_static_pub.publish(TFMessage(transforms=[tr]))

    def _tick(self) -> None:
        """Step the simulation and publish the frame (serialised once by ``FrameEncoder``)."""
        t0 = time.perf_counter()
        self.sim.step()
        states = self.sim.states()
        self.encoder.body_tf = self._body_tf
        frame = self.encoder.encode(self.sim.time, states) if states else []
        for topic, _msgtype, data in frame:
            pub = self._out.get(topic)
            if pub is not None:
                pub.publish(data)
        if not states:
            empty = pmsg.PedestrianStateArray(header=Header(stamp=self._stamp(), frame_id=self.frame_id))
            self.state_pub.publish(empty)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=self._stamp()))
        if self.recorder is not None and states:
            self.recorder.write_frame(self.sim.time, states)
        self.tick_times.append(time.perf_counter() - t0)
        del self.tick_times[:-300]

    def destroy_node(self) -> None:
        """Close the bag and the simulation, then the node."""
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        self.sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``pedestrian_node`` (spins until Ctrl-C, then shuts down cleanly)."""
    rclpy.init(args=args)
    node = PedestrianNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
