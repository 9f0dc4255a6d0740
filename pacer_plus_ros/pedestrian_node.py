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

SUMO co-simulation (parameter ``sumo_config``: a ``.sumocfg`` or ``town``): SUMO (libsumo, in this
process) owns the traffic; SUMO pedestrians near ``sumo_focus`` become pacer_plus pedestrians
(``sumo_<person>``, published like any other), pedestrians spawned through ROS are mirrored into
SUMO as persons ``ros_<id>`` so that cars react to them, and the SUMO agents are published as
``/sumo/markers``. The terrain is built from the network. If SUMO fails, the error is logged once and
the pedestrians go on without traffic.
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path as Path_

import numpy as np
import rclpy
import rclpy.executors
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Transform, TransformStamped
from nav_msgs.msg import Path
from pacer_plus import msg as pmsg
from pacer_plus import srv as psrv
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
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
from pacer_plus_core.sumo.config import parse_focus
from pacer_plus_ros.convert import MessageError, command_fields, joint_trajectory_track, path_to_trajectory
from pacer_plus_ros.params import FIXED, PARAMETERS, Shard

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
MAX_CATCH_UP = 8
"""The most frames one late timer callback runs to catch up with the wall clock (267 ms at 30 Hz)."""
QUIET_PUBLISHER = PublisherEventCallbacks(use_default_callbacks=False)
"""A per-pedestrian publisher's QoS events: none (see ``PedestrianNode._input_events``)."""


class PedestrianNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__("pedestrian_node", **kwargs)
        for name, (default, text) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        self.shard = Shard.parse(p["shard"])
        if self.shard.count > 1 and p["sumo_config"]:
            raise ValueError("shard: SUMO co-simulation runs in one node (shard 0/1)")
        self.frame_id = p["frame_id"]
        self._body_tf = bool(p["publish_body_tf"])
        self.prefix = "/" + p["topic_prefix"].strip("/")
        from pacer_plus_core.runtime.session import resolve_policy

        policy = resolve_policy(p["policy"], None if p["assist"] < 0 else float(p["assist"]),
                                None if p["assist_boost"] < 0 else float(p["assist_boost"]))
        if policy is None:
            self.get_logger().warning("no policy loaded: every pedestrian is KINEMATIC (planner playback, no physics)")
        from pacer_plus_core.terrain import make_terrain

        self.bridge = None
        if p["sumo_config"]:
            self.bridge = self._start_sumo(p, policy)
            self.sim = self.bridge.sim
        else:
            self.sim = Simulation(make_terrain(p["terrain"], seed=int(p["terrain_seed"])), policy=policy, seed=0)
        self.sim.planner.warm()  # path topics re-plan in its worker process: started before the first one
        self.recorder = None
        if p["record"]:
            from pacer_plus_core.recording import BagRecorder

            bag = p["bag_path"] if self.shard.count == 1 else f"{p['bag_path']}_shard{self.shard.index}"
            self.recorder = BagRecorder(bag, frame_id=self.frame_id)
            self.recorder.add_static(0.0)
        from pacer_plus_core.recording.bag import FrameEncoder

        self.encoder = FrameEncoder(self.frame_id, self.prefix, bool(p["publish_body_tf"]))
        self.encoder.marker_ids = (self.shard.index, self.shard.count)  # distinct marker ids across shards
        self._urdf: dict[BodyParams, str] = {}
        self._ped_pubs: dict[str, tuple] = {}
        self._subs: dict[str, list] = {}
        self._last_motion: dict[str, tuple] = {}  # pid -> the last motion content applied (names, rows, times)
        self.tf_pub = self.create_publisher(TFMessage, "/tf", 100)
        self.tf_static_pub = self.create_publisher(TFMessage, "/tf_static", LATCHED)
        self.marker_pub = self.create_publisher(MarkerArray, f"{self.prefix}/markers", 10)
        self.state_pub = self.create_publisher(pmsg.PedestrianStateArray, f"{self.prefix}/states", 10)
        clock = p["publish_clock"] and self.shard.index == 0  # one clock: shard 0's
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if clock else None
        self.sumo_marker_pub = self.create_publisher(MarkerArray, "/sumo/markers", 10) if self.bridge else None
        self._out = {
            "/tf": self.tf_pub,
            f"{self.prefix}/markers": self.marker_pub,
            f"{self.prefix}/states": self.state_pub,
        }  # FrameEncoder topic -> publisher; + joint states
        self.create_subscription(pmsg.PedestrianCommand, f"{self.prefix}/command",
                                 lambda msg: self._on_command(msg), 100)  # fmt: skip
        self._forward = None
        if self.shard.index == 0:  # one server per service: shard 0 hands other shards' requests on as commands
            self.create_service(psrv.SpawnPedestrian, f"{self.prefix}/spawn", self._on_spawn)
            self.create_service(psrv.RemovePedestrian, f"{self.prefix}/remove", self._on_remove)
            if self.shard.count > 1:
                self._forward = self.create_publisher(pmsg.PedestrianCommand, f"{self.prefix}/command", 100)
        self._publish_static()
        self.tick_times: list[float] = []  # seconds per timer callback, the last 300
        self._due: float | None = None  # wall time (monotonic) the next frame is due
        self.frames_skipped = 0  # frames not run because the node fell more than MAX_CATCH_UP behind
        self.timer = self.create_timer(1.0 / float(p["rate"]), self._tick)
        self.discovery = self.create_timer(float(p["discovery_period"]), self._discover)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._path_re = re.compile(rf"^{re.escape(self.prefix)}/([^/]+)/path$")

    def _start_sumo(self, p: dict, policy):
        from pacer_plus_core.sumo.bridge import BridgeConfig, ContentRule, SumoBridge
        from pacer_plus_core.sumo.town import make_town

        cfg = p["sumo_config"]
        if cfg == "town":
            import tempfile

            cfg = make_town(tempfile.mkdtemp(prefix="pacer_plus_town_"), seed=int(p["sumo_seed"]))
        bcfg = BridgeConfig(Path_(cfg), float(p["sumo_physics_radius"]), int(p["sumo_max_physics"]),
                            kinematic_radius=float(p["sumo_kinematic_radius"]),
                            focus=parse_focus(p["sumo_focus"], "sumo_focus"),
                            focus_vehicle=p["sumo_focus_vehicle"] or None,
                            seed=int(p["sumo_seed"]),
                            content_rules=(ContentRule(),) if p["sumo_wave_at_stopped_cars"] else ())  # fmt: skip
        bridge = SumoBridge(bcfg, policy=policy)
        self.get_logger().info(f"SUMO co-simulation of {cfg} (focus {bridge.focus.round(1).tolist()}); "
                               "the terrain comes from the network")  # fmt: skip
        return bridge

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
                self._due = None  # the new rate's frames count from its first tick
            elif prm.name == "default_mode" and prm.value not in ("physics", "kinematic"):
                return SetParametersResult(successful=False, reason="default_mode must be physics or kinematic")
            elif prm.name == "publish_body_tf":
                self._body_tf = bool(prm.value)
            elif prm.name == "sumo_focus":
                try:
                    focus = parse_focus(prm.value, "sumo_focus")
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
                if self.bridge is not None and focus is not None:
                    self.bridge.focus = np.array(focus)
            elif prm.name in FIXED or prm.name.startswith("sumo_"):
                return SetParametersResult(successful=False, reason=f"{prm.name} is fixed at start-up")
        return SetParametersResult(successful=True)

    def _defaults(self) -> dict:
        return {"speed": float(self._param("default_speed")), "height": float(self._param("default_height")),
                "mass": float(self._param("default_mass")), "sex": self._param("default_sex")}  # fmt: skip

    # -- inputs ---------------------------------------------------------------------------------
    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            m = self._path_re.match(topic)
            if m and "nav_msgs/msg/Path" in types and m.group(1) not in self._subs and self.shard.owns(m.group(1)):
                self._subscribe(m.group(1))

    def _subscribe(self, pid: str) -> None:
        if pid in self._subs:
            return
        self._subs[pid] = [
            self.create_subscription(Path, f"{self.prefix}/{pid}/path", lambda msg, pid=pid: self._on_path(pid, msg),
                                     10, event_callbacks=self._input_events(f"{self.prefix}/{pid}/path")),
            self.create_subscription(JointTrajectory, f"{self.prefix}/{pid}/motion",
                                     lambda msg, pid=pid: self._on_motion(pid, msg), 10,
                                     event_callbacks=self._input_events(f"{self.prefix}/{pid}/motion")),
        ]  # fmt: skip

    def _input_events(self, topic: str) -> SubscriptionEventCallbacks:
        """A per-pedestrian input's QoS events: only an incompatible publisher (warned about, it would deliver nothing).

        rclpy's default adds two event handlers to every subscription and publisher, and the
        single-threaded executor rebuilds its wait set from all of them before every callback:
        with 20 pedestrians, 160 handlers cost more CPU than the 30 Hz loop (docs/performance.md).
        The per-pedestrian publishers get none.
        """

        def incompatible(event) -> None:
            self._warn(f"{topic}: a publisher offers incompatible QoS ({event.last_policy_kind.name}); "
                       "its messages are not received")  # fmt: skip

        return SubscriptionEventCallbacks(incompatible_qos=incompatible, use_default_callbacks=False)

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text)

    def _on_path(self, pid: str, msg) -> None:
        try:
            traj = path_to_trajectory(msg, self.frame_id, float(self._param("default_speed")))
            if self._known(pid):  # planned off the publishing loop; a repeated path costs nothing
                self.sim.request_path(pid, traj)
            else:
                d = self._defaults()
                self._spawn(pid, traj, BodyParams(d["height"], d["mass"], Sex(d["sex"])), None, None, 0.0, None)
        except (MessageError, ValueError, KeyError) as exc:
            self._warn(f"{self.prefix}/{pid}/path rejected: {exc}")

    def _on_motion(self, pid: str, msg) -> None:
        try:
            key = (tuple(msg.joint_names), tuple((tuple(pt.positions), pt.time_from_start.sec,
                                                  pt.time_from_start.nanosec) for pt in msg.points))  # fmt: skip
            if self._last_motion.get(pid) == key and self._known(pid):
                return  # re-published unchanged: nothing to re-plan
            track = joint_trajectory_track(msg)  # checked here; made into a clip where it is planned
            if not self._known(pid):
                raise MessageError(f"no pedestrian {pid!r} yet (publish its path first)")
            self.sim.request_content(pid, track, track.bodies)  # planned off the publishing loop
            self._last_motion[pid] = key
        except (MessageError, ValueError, KeyError) as exc:
            self._warn(f"{self.prefix}/{pid}/motion rejected: {exc}")

    def _spawn(self, pid, traj, body, content, parts, delay, mode) -> None:
        kwargs = {"body": body, "content": content, "parts": parts, "start_time": self.sim.time + delay,
                  "mode": mode or self._param("default_mode")}  # fmt: skip
        if self.bridge is not None and self.bridge.running:
            from pacer_plus_core.sumo.bridge import SumoError

            try:  # mirrored as a SUMO person so that cars react to it
                self.bridge.add_pedestrian(f"ros_{pid}", traj, rid=pid, **kwargs)
            except SumoError as exc:
                self._warn(f"{exc}; {pid} walks without a SUMO mirror (cars do not see it)")
                self.sim.add(pid, traj, **kwargs)
        else:  # planned off the publishing loop: it appears when its plan is ready
            self.sim.request_add(pid, traj, **kwargs)
        self._subscribe(pid)
        self._announce(pid, body, traj)
        self.get_logger().info(f"pedestrian {pid} spawned ({kwargs['mode']})")

    def _known(self, pid: str) -> bool:
        """A pedestrian of this node, or one whose spawn is still planning."""
        return pid in self.sim.pedestrians or self.sim.pending(pid)

    def _announce(self, pid: str, body: BodyParams, traj) -> None:
        """Publishers and the latched URDF of a new pedestrian (and its bag entry)."""
        if pid not in self._ped_pubs:
            joints = f"{self.prefix}/{pid}/joint_states"
            self._ped_pubs[pid] = (
                self.create_publisher(JointState, joints, 10, event_callbacks=QUIET_PUBLISHER),
                self.create_publisher(String, f"{self.prefix}/{pid}/robot_description", LATCHED,
                                      event_callbacks=QUIET_PUBLISHER),
            )
            self._out[joints] = self._ped_pubs[pid][0]
        if body not in self._urdf:
            self._urdf[body] = build_humanoid(body.height, body.mass, body.sex).urdf()
        self._ped_pubs[pid][1].publish(String(data=self._urdf[body]))
        if self.recorder is not None:
            self.recorder.add_pedestrian(pid, self.sim.time, self._urdf[body], traj.points)

    def _apply_command(self, msg) -> str:
        if not self.shard.owns(str(msg.id)):  # another shard's pedestrian: that shard applies it
            return f"{msg.id} is shard {self.shard.owner(str(msg.id))}'s"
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
            if not self._known(pid):
                raise MessageError(f"command: no pedestrian {pid!r} to update")
            if f.get("trajectory") is not None:  # planned off the publishing loop, as a path topic's
                self.sim.request_path(pid, f["trajectory"])
            if f["content"] is not None or f["parts"] is not None:
                self.sim.request_content(pid, f["content"], f["parts"])
            if f["mode"]:
                if pid not in self.sim.pedestrians:
                    raise MessageError(f"command: {pid} is still being planned; send its mode again")
                self.sim.update(pid, mode=f["mode"])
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
            if self._forward is not None and not self.shard.owns(str(request.command.id)):
                command_fields(request.command, self.frame_id, self._defaults())  # refused here if malformed
                self._forward.publish(request.command)
                response.message = f"spawned {request.command.id} in shard {self.shard.owner(request.command.id)}"
                response.success = True
                return response
            response.message, response.success = self._apply_command(request.command), True
        except (MessageError, ValueError, KeyError) as exc:
            response.message, response.success = str(exc), False
            self._warn(f"{self.prefix}/spawn rejected: {exc}")
        return response

    def _on_remove(self, request, response):
        pid = str(request.id)
        if self._forward is not None and not self.shard.owns(pid):  # the owner removes it (if it is there)
            self._forward.publish(pmsg.PedestrianCommand(action=pmsg.PedestrianCommand.REMOVE, id=pid))
            response.message, response.success = f"removed {pid} in shard {self.shard.owner(pid)}", True
            return response
        response.message = self._remove(pid)
        response.success = response.message.startswith("removed")
        return response

    def _remove(self, pid: str) -> str:
        if not self._known(pid):
            return f"no pedestrian {pid!r}"
        if self.bridge is not None:
            self.bridge.remove_pedestrian(pid)
        else:
            self.sim.remove(pid)
        self._forget(pid)
        marker = Marker(header=Header(frame_id=self.frame_id), ns="pedestrians", id=self.encoder.marker_id(pid),
                        action=Marker.DELETE)  # fmt: skip
        self.marker_pub.publish(MarkerArray(markers=[marker]))
        self.get_logger().info(f"pedestrian {pid} removed")
        return f"removed {pid}"

    def _forget(self, pid: str) -> None:
        """Destroy a removed pedestrian's publishers and input subscriptions (a DELETE marker clears its body).

        A node that runs for hours sees pedestrians come and go (SUMO's persons, spawn and remove
        commands); their topics must go with them. A client that still advertises the path topic is
        subscribed to again by discovery, and its next path spawns the pedestrian anew.
        """
        self._last_motion.pop(pid, None)
        for pub in self._ped_pubs.pop(pid, ()):
            self._out.pop(pub.topic_name, None)
            self.destroy_publisher(pub)
        for sub in self._subs.pop(pid, ()):
            self.destroy_subscription(sub)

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
        """The timer's callback: the frames due since the last one, at ``rate`` Hz of wall time.

        A callback that comes late (the executor busy with input, the process descheduled on a
        loaded machine) steps and publishes the frames it missed, so that the simulation keeps
        pace with the wall clock and a subscriber gets every frame; more than ``MAX_CATCH_UP``
        frames behind, the rest are skipped (counted in ``frames_skipped``) rather than run back to back.
        """
        t0 = time.perf_counter()
        period = 1.0 / float(self._param("rate"))
        now = time.monotonic()
        if self._due is None or now - self._due > MAX_CATCH_UP * period:
            if self._due is not None:
                self.frames_skipped += int((now - self._due) / period)
            self._due = now
        frames = 0
        while now >= self._due - 0.5 * period and frames < MAX_CATCH_UP:
            self._frame()
            self._due += period
            frames += 1
        self.tick_times.append(time.perf_counter() - t0)
        del self.tick_times[:-300]

    def _frame(self) -> None:
        """Step the simulation and publish the frame (serialised once by ``FrameEncoder``)."""
        if self.bridge is not None and self.bridge.running:
            self.bridge.step()
            if not self.bridge.running:
                self.get_logger().error(f"SUMO co-simulation stopped ({self.bridge.stats.errors[-1]}); "
                                        "the pedestrians go on without traffic")  # fmt: skip
        else:
            self.sim.step()
        states = self.sim.states()
        if len(self._ped_pubs) > len(states):  # pedestrians the SUMO bridge let go of: their topics go too
            for pid in set(self._ped_pubs) - set(states.pids) - set(self.sim.pedestrians):
                if not self.sim.pending(pid):  # (a spawn still planning keeps its topics)
                    self._forget(pid)
        for pid in states.pids:  # pedestrians the SUMO bridge took over appear here first
            if pid not in self._ped_pubs:
                p = self.sim.pedestrians[pid]
                self._announce(pid, p.body, p.trajectory)
        if self.sumo_marker_pub is not None and self.bridge.running:
            from pacer_plus_core.sumo.markers import agent_markers_cdr

            self.sumo_marker_pub.publish(agent_markers_cdr(self.bridge, self.sim.time, self.frame_id))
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

    def destroy_node(self) -> None:
        """Close the bag and the simulation, then the node."""
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        if self.bridge is not None:
            self.bridge.close()  # SUMO and the simulation
        else:
            self.sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``pedestrian_node`` (spins until Ctrl-C, then shuts down cleanly)."""
    rclpy.init(args=args)
    try:
        node = PedestrianNode()
    except ValueError as exc:  # a bad parameter: one line, no traceback
        print(f"pedestrian_node: {exc}", file=sys.stderr)
        rclpy.shutdown()
        return 2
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
    sys.exit(main())
