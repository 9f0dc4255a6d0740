"""A rosbag2 writer for pedestrians: MCAP storage, metadata version 9.

Topics (DESIGN.md): ``/tf`` (``map → ped_<id>/<Body>``, depth 100), ``/tf_static`` (transient
local), ``/pedestrians/<id>/joint_states`` (the 69 ``<Body>_x/_y/_z`` hinges), ``/pedestrians/markers``
(one sphere per body, for Foxglove/RViz without URDF), ``/pedestrians/<id>/path`` (its trajectory,
latched) and ``/pedestrians/<id>/robot_description`` (its URDF, latched). Messages are serialised
with the rosbags Jazzy typestore (byte-exact CDR that rclpy, mcap-ros2 and Foxglove decode).
Per-topic QoS goes into the bag metadata (reliable, depth 10; /tf depth 100; latched topics
transient-local, depth 1). The custom ``PedestrianStateArray`` arrives with the ROS message package.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from pacer_plus_core import conventions as cv

_TS = get_typestore(Stores.ROS2_JAZZY)
T = _TS.types


_ZERO = QosTime(sec=0, nsec=0)


def _qos(depth: int, latched: bool = False) -> Qos:
    """DESIGN.md's QoS: reliable, keep-last ``depth``, volatile (transient-local when latched)."""
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE, _ZERO, _ZERO,
               QosLiveliness.AUTOMATIC, _ZERO, False)  # fmt: skip


_TOPIC_QOS = {"/tf": _qos(100), "/tf_static": _qos(1, latched=True)}


def _topic_qos(topic: str) -> Qos:
    if topic.endswith(("/robot_description", "/path")):
        return _qos(1, latched=True)
    return _TOPIC_QOS.get(topic, _qos(10))


def _stamp(t: float):
    sec = int(np.floor(t))
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9) % 1_000_000_000)


class BagRecorder:
    """Write pedestrian frames into ``path`` (a rosbag2 directory; must not exist)."""

    def __init__(self, path: str | Path, frame_id: str = "map") -> None:
        self.path = Path(path)
        self.frame_id = frame_id
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self._conns: dict[str, object] = {}
        self.counts: dict[str, int] = {}

    def _conn(self, topic: str, msgtype: str):
        if topic not in self._conns:
            self._conns[topic] = self.writer.add_connection(
                topic, msgtype, typestore=_TS, offered_qos_profiles=[_topic_qos(topic)]
            )
            self.counts[topic] = 0
        return self._conns[topic]

    def _write(self, topic: str, msgtype: str, t: float, msg) -> None:
        conn = self._conn(topic, msgtype)
        self.writer.write(conn, round(t * 1e9), _TS.serialize_cdr(msg, msgtype))
        self.counts[topic] += 1

    def add_pedestrian(
        self, pid: str, t: float, urdf: str, path_xy: np.ndarray, path_z: np.ndarray | None = None
    ) -> None:
        """Latched per-pedestrian topics: robot description and trajectory."""
        self._write(
            f"/pedestrians/{pid}/robot_description", "std_msgs/msg/String", t, T["std_msgs/msg/String"](data=urdf)
        )
        header = T["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=self.frame_id)
        poses = []
        for k, (x, y) in enumerate(path_xy):
            z = 0.0 if path_z is None else float(path_z[k])
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=z),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            )
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose))
        self._write(
            f"/pedestrians/{pid}/path", "nav_msgs/msg/Path", t, T["nav_msgs/msg/Path"](header=header, poses=poses)
        )

    def write_frame(self, t: float, states: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]) -> None:
        """One frame: ``{id: (body positions (24, 3), rotations (24, 4), hinge angles (69,), their rates)}``."""
        stamp = _stamp(t)
        transforms, markers = [], []
        for pid, (pos, rot, q, dq) in states.items():
            for b, name in enumerate(cv.BODY_NAMES):
                tr = T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](
                        x=float(pos[b, 0]), y=float(pos[b, 1]), z=float(pos[b, 2])
                    ),
                    rotation=T["geometry_msgs/msg/Quaternion"](w=float(rot[b, 0]), x=float(rot[b, 1]),
                                                               y=float(rot[b, 2]), z=float(rot[b, 3])),
                )  # fmt: skip
                header = T["std_msgs/msg/Header"](stamp=stamp, frame_id=self.frame_id)
                transforms.append(
                    T["geometry_msgs/msg/TransformStamped"](
                        header=header, child_frame_id=f"ped_{pid}/{name}", transform=tr
                    )
                )
                markers.append(self._marker(pid, b, pos[b], stamp))
            js = T["sensor_msgs/msg/JointState"](header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                                                  name=list(cv.JOINT_NAMES), position=np.asarray(q, dtype=np.float64),
                                                  velocity=np.asarray(dq, dtype=np.float64),
                                                  effort=np.zeros(0))  # fmt: skip
            self._write(f"/pedestrians/{pid}/joint_states", "sensor_msgs/msg/JointState", t, js)
        self._write("/tf", "tf2_msgs/msg/TFMessage", t, T["tf2_msgs/msg/TFMessage"](transforms=transforms))
        self._write("/pedestrians/markers", "visualization_msgs/msg/MarkerArray", t,
                    T["visualization_msgs/msg/MarkerArray"](markers=markers))  # fmt: skip

    def _marker(self, pid: str, b: int, p: np.ndarray, stamp):
        m = T["visualization_msgs/msg/Marker"]
        return m(
            header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=self.frame_id), ns=f"ped_{pid}", id=b, type=2,
            action=0, pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=T["geometry_msgs/msg/Vector3"](x=0.08, y=0.08, z=0.08),
            color=T["std_msgs/msg/ColorRGBA"](r=0.9, g=0.5, b=0.3, a=1.0),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=200_000_000), frame_locked=False,
            points=[], colors=[], texture_resource="", texture=T["sensor_msgs/msg/CompressedImage"](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=""), format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False,
        )  # fmt: skip

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml and the MCAP summary)."""
        self.writer.close()
