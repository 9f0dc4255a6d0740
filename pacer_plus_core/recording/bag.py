"""A rosbag2 writer for pedestrians: MCAP storage, metadata version 9, written with ``rosbags``.

Topics (DESIGN.md): ``/tf`` (``map → ped_<id>/<Body>``, depth 100), ``/tf_static`` (``map →
pacer_plus/terrain``, transient local), ``/pedestrians/<id>/joint_states`` (the 69
``<Body>_x/_y/_z`` hinges), ``/pedestrians/markers`` (one sphere list per pedestrian, for
Foxglove/RViz without URDF), ``/pedestrians/states`` (``pacer_plus/msg/PedestrianStateArray``, its
definition registered from ``msg_defs/`` so that readers decode it), ``/pedestrians/<id>/path`` and
``/pedestrians/<id>/robot_description`` (latched). Per-topic QoS goes into the bag metadata.

**Speed.** Serialising ~1,200 transforms and markers per frame through rosbags' generic CDR code
costs ~250 ms for 50 pedestrians. The per-frame messages therefore go through ``CdrTemplate``: the
message is serialised once by rosbags with sentinel numbers in its varying fields, the sentinels'
byte offsets are found, and later frames only overwrite those bytes (byte-exact to rosbags; tested).
A frame's messages are then appended to the pending MCAP chunk in one write (``chunks.append_messages``):
rosbags' ``Writer.write`` checks each message's connection against a list of all of them and builds
each record in its own buffer, ~60 µs a message at 1,000 pedestrians (the 1,000 joint states of a
frame took 60 ms); the batch writes the same records (the MCAP ``Message`` layout, byte-exact to
rosbags' own, tested) and keeps rosbags' counts and chunk index. The file's bytes reach the disk on
a thread of their own (``writebehind.WriteBehind``: ~3 MB a frame at 1,000 pedestrians). rosbags'
YAML (QoS profiles, ``metadata.yaml``) is dumped with libyaml (``chunks.libyaml_emitter``).

**Crash safety.** Every ``flush_s`` of simulated time the pending MCAP chunk is closed and the file
flushed (rosbags would otherwise buffer up to 1 MiB; the flush waits for the writer thread), so a
killed process loses at most that much;
``close()`` (also on Ctrl-C, through the callers' ``finally``) writes the summary and
``metadata.yaml``. ``repair()`` rebuilds a readable bag from the chunks of a crashed recording.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pacer_plus_core import conventions as cv
from pacer_plus_core.recording.chunks import append_messages, close_chunk, libyaml_emitter
from pacer_plus_core.recording.writebehind import WriteBehind
from pacer_plus_core.runtime.pedestrian import StateBatch

_PREFIXES = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(":") if p]
MSG_DIRS = (Path(__file__).resolve().parents[2] / "msg_defs" / "msg",
            *(Path(p) / "share" / "pacer_plus" / "msg" for p in _PREFIXES))  # fmt: skip
"""Where the project's ``.msg`` files are found: the source tree, else a ROS install's share/pacer_plus/msg."""


@functools.cache
def typestore():
    """The Jazzy typestore with the ``pacer_plus/msg/*`` types registered from ``msg_defs/``."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for folder in MSG_DIRS:
        for f in sorted(folder.glob("*.msg")):
            types.update(get_types_from_msg(f.read_text(), f"pacer_plus/msg/{f.stem}"))
        if types:
            break
    if "pacer_plus/msg/PedestrianStateArray" not in types:
        raise FileNotFoundError(f"pacer_plus message definitions not found in {', '.join(map(str, MSG_DIRS))}")
    store.register(types)
    return store


_TS = typestore()


@functools.cache
def _definition(msgtype: str) -> tuple[str, str]:
    """A message type's definition text and RIHS01 hash (the same for every topic of the type)."""
    return _TS.generate_msgdef(msgtype, ros_version=2)[0], _TS.hash_rihs01(msgtype)


T = _TS.types
STATE_ARRAY = "pacer_plus/msg/PedestrianStateArray"
STATE_NUMBERS = 20
"""Numbers per pedestrian in a ``PedestrianStateArray`` template (``_states_builder``)."""
_ZERO = QosTime(sec=0, nsec=0)


def _qos(depth: int, latched: bool = False) -> Qos:
    """DESIGN.md's QoS: reliable, keep-last ``depth``, volatile (transient-local when latched)."""
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE, _ZERO, _ZERO,
               QosLiveliness.AUTOMATIC, _ZERO, False)  # fmt: skip


_TOPIC_QOS = {"/tf": _qos(100), "/tf_static": _qos(1, latched=True)}


def topic_qos(topic: str) -> Qos:
    """The QoS a topic is offered with."""
    if topic.endswith(("/robot_description", "/path")):
        return _qos(1, latched=True)
    return _TOPIC_QOS.get(topic, _qos(10))


def serialize(msg, msgtype: str) -> bytes:
    """CDR bytes of a message built from ``T`` (for bag writers and ROS publishers alike)."""
    return bytes(_TS.serialize_cdr(msg, msgtype))


def stamp(t: float):
    """A ``builtin_interfaces/Time`` for ``t`` seconds."""
    sec = int(np.floor(t))
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9) % 1_000_000_000)


def _header(t: float, frame_id: str):
    return T["std_msgs/msg/Header"](stamp=stamp(t), frame_id=frame_id)


class CdrTemplate:
    """Fast re-serialisation of a message whose layout is fixed and whose numbers change.

    Args:
        build: ``build(values, sec, nanosec) -> message`` where ``values`` is a float64 array of
            ``size`` numbers placed in the message's float64 fields, and the stamp(s) take ``sec`` /
            ``nanosec``.
        size: how many float64 values vary.
        msgtype: the message type name.
    """

    _SEC, _NSEC = 0x5EC5EC5E, 0x2ABCDE7F  # sentinel stamp (nanosec < 1e9)

    def __init__(self, build: Callable | None, size: int, msgtype: str) -> None:
        self.build, self.size, self.msgtype = build, size, msgtype
        if build is not None:
            raw, offsets, stamps = self.layout(build, size, msgtype)
            self._set(raw, offsets, stamps)

    @classmethod
    def layout(cls, build: Callable, size: int, msgtype: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``build``'s message serialised by rosbags with sentinels in its numbers.

        Returns its bytes, the byte offset of each of the ``size`` float64 values, and the offsets of its stamps.
        """
        rng = np.random.default_rng(12345)
        sentinels = rng.uniform(1.0, 2.0, size) * 1e-200  # byte patterns that occur nowhere else
        raw = np.frombuffer(_TS.serialize_cdr(build(sentinels, cls._SEC, cls._NSEC), msgtype), dtype=np.uint8)
        data = raw.tobytes()
        offsets = cls._locate(raw, sentinels, msgtype)
        stamp_bytes = np.array([cls._SEC, cls._NSEC], dtype="<u4").tobytes()
        stamps, start = [], 0
        while (pos := data.find(stamp_bytes, start)) >= 0:
            stamps.append(pos)
            start = pos + 8
        return raw, offsets, np.asarray(stamps, dtype=np.int64)

    @classmethod
    def of_layout(cls, raw: list[np.ndarray], offsets: list[np.ndarray], stamps: list[np.ndarray],
                  msgtype: str) -> CdrTemplate:  # fmt: skip
        """A template from a layout put together elsewhere from blocks (``tf_template``, ``markers_template``).

        ``raw``: the message's bytes in pieces; ``offsets`` and ``stamps``: the pieces' float64 and
        stamp byte offsets, already counted from the message's start (``layout``'s arrays, in pieces).
        """
        empty = np.zeros(0, dtype=np.int64)
        offsets = np.concatenate(offsets) if offsets else empty
        tpl = cls(None, len(offsets), msgtype)
        tpl._set(np.concatenate(raw), offsets, np.concatenate(stamps) if stamps else empty)
        return tpl

    def _set(self, raw: np.ndarray, offsets: np.ndarray, stamps: np.ndarray) -> None:
        self.template = raw.copy()
        # CDR aligns float64 fields to 8 bytes and stamps to 4 from one origin: they are written
        # through float64 / uint32 views of the bytes
        self._f8 = self._view_index(offsets, 8)
        self._u4 = self._view_index(np.stack([stamps, stamps + 4], axis=1).ravel(), 4)

    def _view_index(self, offsets: np.ndarray, size: int) -> tuple[int, int, np.ndarray] | None:
        """``(start, count, item indices)`` of byte ``offsets`` in a ``size``-byte view (None: no offsets)."""
        if not len(offsets):
            return None
        start = int(offsets[0]) % size
        if np.any(offsets % size != start):
            raise RuntimeError(f"{self.msgtype}: {size}-byte fields not aligned alike (not CDR)")
        return start, (len(self.template) - start) // size, (offsets - start) // size

    @staticmethod
    def _locate(raw: np.ndarray, sentinels: np.ndarray, msgtype: str) -> np.ndarray:
        """Byte offset of every sentinel, in one pass per alignment (float64 fields are 8-aligned)."""
        order = np.argsort(sentinels)
        ordered = sentinels[order]
        offsets = np.full(len(sentinels), -1, dtype=np.int64)
        for shift in range(8):
            n = (len(raw) - shift) // 8
            vals = raw[shift : shift + 8 * n].view("<f8")
            pos = np.searchsorted(ordered, vals).clip(0, len(ordered) - 1)
            hit = np.flatnonzero(ordered[pos] == vals)
            offsets[order[pos[hit]]] = shift + 8 * hit
            if (offsets >= 0).all():
                return offsets
        missing = int(np.flatnonzero(offsets < 0)[0])
        raise RuntimeError(f"{msgtype}: value {missing} is not a float64 field of the message")

    def serialize(self, values: np.ndarray, t: float) -> bytes:
        """The CDR bytes of ``build(values, stamp(t))``."""
        return self.serialize_block(np.asarray(values, dtype="<f8").reshape(1, -1), t)[0].tobytes()


    def serialize_block(self, values: np.ndarray, t: float) -> np.ndarray:
        """``serialize`` of each row of ``values (N, size)`` at one stamp: a ``(N, L)`` uint8 array, one numpy pass."""
        s = stamp(t)
        n = len(values)
        buf = np.tile(self.template, (n, 1))
        if self._f8 is not None:
            start, count, idx = self._f8
            buf[:, start : start + 8 * count].view("<f8")[:, idx] = np.asarray(values, dtype="<f8").reshape(n, -1)
        if self._u4 is not None:
            start, count, idx = self._u4
            buf[:, start : start + 4 * count].view("<u4")[:, idx] = np.tile(np.array([s.sec, s.nanosec], "<u4"),
                                                                            len(idx) // 2)  # fmt: skip
        return buf

    def serialize_many(self, values: np.ndarray, t: float) -> list[bytes]:
        """``serialize`` for each row of ``values (N, size)`` at one stamp."""
        return [row.tobytes() for row in self.serialize_block(values, t)]


def _tf_builder(pids: tuple[str, ...], frame_id: str, bodies: tuple[str, ...] = cv.BODY_NAMES):
    def build(values, sec, nsec):
        v = values.reshape(len(pids), len(bodies), 7)
        st = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
        out = []
        for i, pid in enumerate(pids):
            for b, name in enumerate(bodies):
                x = v[i, b]
                tr = T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=x[0], y=x[1], z=x[2]),
                    rotation=T["geometry_msgs/msg/Quaternion"](x=x[4], y=x[5], z=x[6], w=x[3]))  # fmt: skip
                out.append(T["geometry_msgs/msg/TransformStamped"](
                    header=T["std_msgs/msg/Header"](stamp=st, frame_id=frame_id),
                    child_frame_id=f"ped_{pid}/{name}", transform=tr))  # fmt: skip
        return T["tf2_msgs/msg/TFMessage"](transforms=out)

    return build


_TF_STAND_IN = 0x7E  # "~": the stand-in id's bytes in a TF layout


@functools.lru_cache(maxsize=256)
def _tf_block(id_bytes: int, frame_id: str, bodies: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Byte layouts of one pedestrian's transforms in a ``TFMessage``, for ids of ``id_bytes`` UTF-8 bytes.

    A ``TransformStamped`` starts with 4-byte fields and ends with float64s, so every pedestrian's
    block after the first starts 8-aligned, and the first starts after the 4-byte sequence length:
    rosbags serialises two pedestrians with a stand-in id and the two halves are the layouts
    ``(first bytes, first offsets, first stamps, first id positions, then ...)``: the float64 and
    stamp offsets and where the id's bytes go, relative to the block.
    """
    stand_in = chr(_TF_STAND_IN) * id_bytes
    raw, offsets, stamps = CdrTemplate.layout(_tf_builder((stand_in, stand_in), frame_id, bodies),
                                              2 * len(bodies) * 7, "tf2_msgs/msg/TFMessage")  # fmt: skip
    data = raw.tobytes()
    heads = []  # the start of the id in each transform's child_frame_id ("ped_<id>/<body>")
    for name in bodies * 2:
        heads.append(data.index(f"ped_{stand_in}/{name}\0".encode(), heads[-1] + 1 if heads else 0) + 4)
    per = len(bodies)
    cut = int(offsets[: per * 7].max()) + 8  # the first block ends with its last float64
    start = 8  # after the encapsulation header and the sequence length
    ids = np.add.outer(np.asarray(heads), np.arange(id_bytes))
    first = (raw[start:cut], offsets[: per * 7] - start, stamps[stamps < cut] - start, ids[:per].ravel() - start)
    then = (raw[cut:], offsets[per * 7 :] - cut, stamps[stamps >= cut] - cut, ids[per:].ravel() - cut)
    return (*first, *then)


def tf_template(pids: tuple[str, ...], frame_id: str, bodies: tuple[str, ...] = cv.BODY_NAMES) -> CdrTemplate:
    """The ``CdrTemplate`` of ``_tf_builder(pids, frame_id, bodies)``, put together from per-pedestrian blocks.

    The blocks' layouts depend only on the ids' byte lengths (``_tf_block``, made by rosbags once
    per length); each pedestrian's block is the layout with its id written in. At 1,000 pedestrians
    this takes milliseconds where serialising the message takes ~0.5 s, and a pedestrian coming or
    going rebuilds the message's template (byte-exact with rosbags', ``tests/test_recording.py``).
    """
    head = np.frombuffer(_TS.serialize_cdr(T["tf2_msgs/msg/TFMessage"](transforms=[]), "tf2_msgs/msg/TFMessage"),
                         dtype=np.uint8)[:4]  # the encapsulation header  # fmt: skip
    count = np.frombuffer(np.array([len(pids) * len(bodies)], "<u4").tobytes(), dtype=np.uint8)
    parts, offsets, stamps, at = [head, count], [], [], 8
    for k, pid in enumerate(pids):
        encoded = pid.encode()
        block = _tf_block(len(encoded), frame_id, bodies)
        raw, f8, st, ids = block[:4] if k == 0 else block[4:]
        raw = raw.copy()
        raw[ids] = np.tile(np.frombuffer(encoded, dtype=np.uint8), len(bodies))
        parts.append(raw)
        offsets.append(f8 + at)
        stamps.append(st + at)
        at += len(raw)
    return CdrTemplate.of_layout(parts, offsets, stamps, "tf2_msgs/msg/TFMessage")


def marker(st, frame_id: str, ns: str, mid: int, mtype: int, position=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0),
           scale=(1.0, 1.0, 1.0), color=(1.0, 1.0, 1.0, 1.0), points: list | None = None, text: str = ""):  # fmt: skip
    """A ``visualization_msgs/Marker`` (ADD, 0.2 s lifetime) with every other field at its empty value.

    ``quat`` is w-first; ``points`` are ``geometry_msgs/Point`` messages.
    """
    w, x, y, z = (float(v) for v in quat)
    return T["visualization_msgs/msg/Marker"](
        header=T["std_msgs/msg/Header"](stamp=st, frame_id=frame_id), ns=ns, id=mid, type=mtype, action=0,
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]), z=float(position[2])),
            orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)),
        scale=T["geometry_msgs/msg/Vector3"](x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
        color=T["std_msgs/msg/ColorRGBA"](r=float(color[0]), g=float(color[1]), b=float(color[2]), a=float(color[3])),
        lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=200_000_000), frame_locked=False,
        points=points or [], colors=[], texture_resource="", texture=T["sensor_msgs/msg/CompressedImage"](
            header=T["std_msgs/msg/Header"](stamp=st, frame_id=""), format="", data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text=text, mesh_resource="",
        mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )  # fmt: skip


def _marker_color(index: int) -> tuple[float, float, float, float]:
    """A pedestrian marker's distinct, stable colour (RGBA)."""
    hue = (index * 0.618034) % 1.0
    return (*(float(0.55 + 0.4 * np.cos(2 * np.pi * (hue + k / 3))) for k in range(3)), 1.0)


def _marker(pid: str, points: list, st, frame_id: str, index: int, color: tuple | None = None):
    """A pedestrian's sphere list (one sphere per body), in ``_marker_color(index)`` unless ``color`` is given."""
    return marker(st, frame_id, "pedestrians", index, 7, scale=(0.09, 0.09, 0.09),
                  color=_marker_color(index) if color is None else color, points=points,
                  text=f"ped_{pid}")  # fmt: skip


_MARKER_ID = 0x3C5A7E19  # a stand-in marker id and colour whose bytes occur nowhere else in a layout
_MARKER_RGBA = (1.2345e-30, 2.3456e-31, 3.4567e-32, 4.5678e-33)


@functools.lru_cache(maxsize=512)
def _marker_block(id_bytes: int, frame_id: str, phase: int) -> tuple[np.ndarray, ...]:
    """Byte layout of one pedestrian's marker in a ``MarkerArray`` (an id of ``id_bytes`` UTF-8 bytes).

    The marker starts ``phase`` (0 or 4) bytes past an 8-byte boundary of the CDR origin. Made by
    rosbags: the marker alone starts at phase 4 (after the sequence length); behind a filler marker
    with an id of one to eight bytes it starts at phase 0 for one of them. Returns ``(bytes, float64
    offsets, stamp offsets, marker-id offset, colour offset, id byte positions)`` relative to the
    block's start.
    """
    stand_in = chr(_TF_STAND_IN) * id_bytes
    per = cv.NUM_BODIES * 3
    for filler in [None] if phase == 4 else range(1, 9):
        pids = (stand_in,) if filler is None else ("!" * filler, stand_in)

        def build(values, sec, nsec, pids=pids):
            v = values.reshape(len(pids), cv.NUM_BODIES, 3)
            st = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
            return T["visualization_msgs/msg/MarkerArray"](markers=[
                _marker(pid, [T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]) for p in v[i]], st, frame_id,
                        _MARKER_ID, _MARKER_RGBA) for i, pid in enumerate(pids)])  # fmt: skip

        raw, offsets, stamps = CdrTemplate.layout(build, len(pids) * per, "visualization_msgs/msg/MarkerArray")
        start = int(np.sort(stamps)[2 * (len(pids) - 1)])  # a marker starts with its header's stamp
        if (start - 4) % 8 == phase:
            break
    else:
        raise RuntimeError(f"no filler puts a marker at phase {phase}")  # CDR's alignment makes one
    data = raw.tobytes()
    mid = data.index(np.array([_MARKER_ID], "<i4").tobytes(), start) - start
    rgba = data.index(np.array(_MARKER_RGBA, "<f4").tobytes(), start) - start
    text = data.index(f"ped_{stand_in}\0".encode(), start) + 4 - start
    return (raw[start:], offsets[-per:] - start, stamps[stamps >= start] - start, mid, rgba,
            text + np.arange(id_bytes))  # fmt: skip


def markers_template(pids: tuple[str, ...], frame_id: str, indices: tuple[int, ...]) -> CdrTemplate:
    """The ``CdrTemplate`` of ``_markers_builder(pids, frame_id, indices)``, from per-pedestrian blocks.

    As ``tf_template``: each marker's layout depends on its id's byte length and on where it starts
    (markers end with a bool, so CDR pads the next one to 4 bytes and its float64s to 8);
    ``_marker_block`` makes each once, and each pedestrian's block gets its id, marker id and colour.
    """
    head = np.frombuffer(_TS.serialize_cdr(T["visualization_msgs/msg/MarkerArray"](markers=[]),
                                           "visualization_msgs/msg/MarkerArray"), dtype=np.uint8)[:4]  # fmt: skip
    count = np.frombuffer(np.array([len(pids)], "<u4").tobytes(), dtype=np.uint8)
    parts, offsets, stamps, at = [head, count], [], [], 8
    for pid, index in zip(pids, indices, strict=True):
        pad = -(at - 4) % 4
        if pad:
            parts.append(np.zeros(pad, dtype=np.uint8))
            at += pad
        encoded = pid.encode()
        raw, f8, st, mid, rgba, ids = _marker_block(len(encoded), frame_id, (at - 4) % 8)
        raw = raw.copy()
        raw[mid : mid + 4] = np.frombuffer(np.array([index], "<i4").tobytes(), dtype=np.uint8)
        raw[rgba : rgba + 16] = np.frombuffer(np.array(_marker_color(index), "<f4").tobytes(), dtype=np.uint8)
        raw[ids] = np.frombuffer(encoded, dtype=np.uint8)
        parts.append(raw)
        offsets.append(f8 + at)
        stamps.append(st + at)
        at += len(raw)
    return CdrTemplate.of_layout(parts, offsets, stamps, "visualization_msgs/msg/MarkerArray")


def _markers_builder(pids: tuple[str, ...], frame_id: str, indices: tuple[int, ...]):
    def build(values, sec, nsec):
        v = values.reshape(len(pids), cv.NUM_BODIES, 3)
        st = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
        markers = [_marker(pid, [T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]) for p in v[i]], st, frame_id,
                           indices[i]) for i, pid in enumerate(pids)]  # fmt: skip
        return T["visualization_msgs/msg/MarkerArray"](markers=markers)

    return build


def _states_builder(pids: tuple[str, ...], flags: tuple, frame_id: str):
    """``PedestrianStateArray`` builder.

    Per pedestrian 20 numbers: pelvis position, w-first rotation, linear and angular velocity,
    trajectory and tracking error, assist force, torque, share of body weight, peak and duty.
    """

    def build(values, sec, nsec):
        v = values.reshape(len(pids), STATE_NUMBERS)
        v3, st = T["geometry_msgs/msg/Vector3"], T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
        items = []
        for i, pid in enumerate(pids):
            x = v[i]
            mode, fallen, recovering, falls, released, touched = flags[i]
            pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x[0], y=x[1], z=x[2]),
                                               orientation=T["geometry_msgs/msg/Quaternion"](x=x[4], y=x[5], z=x[6],
                                                                                             w=x[3]))  # fmt: skip
            twist = T["geometry_msgs/msg/Twist"](linear=v3(x=x[7], y=x[8], z=x[9]),
                                                 angular=v3(x=x[10], y=x[11], z=x[12]))  # fmt: skip
            items.append(T["pacer_plus/msg/PedestrianState"](
                id=pid, mode=mode, pose=pose, twist=twist, fallen=fallen, recovering=recovering, falls=falls,
                trajectory_error=x[13], tracking_error=x[14], assist_force=x[15], assist_torque=x[16],
                assist_force_bw=x[17], assist_force_peak=x[18], assist_duty=x[19], assist_released=released,
                vehicle_contact=touched))  # fmt: skip
        return T[STATE_ARRAY](header=T["std_msgs/msg/Header"](stamp=st, frame_id=frame_id), pedestrians=items)

    return build


def _joint_state_build(values, sec, nsec):
    q, dq = values[: cv.NUM_DOF], values[cv.NUM_DOF :]
    return T["sensor_msgs/msg/JointState"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=""),
        name=list(cv.JOINT_NAMES), position=np.asarray(q, dtype=np.float64),
        velocity=np.asarray(dq, dtype=np.float64), effort=np.zeros(0))  # fmt: skip


class FrameEncoder:
    """CDR bytes of one frame's messages, shared by the bag writer and the ROS node.

    Args:
        frame_id: world frame of TF, markers and states.
        prefix: topic prefix of the pedestrian topics.
        body_tf: TF for every body (else only ``frame_id → ped_<id>/Pelvis``).
    """

    MAX_TEMPLATES = 64

    def __init__(self, frame_id: str = "map", prefix: str = "/pedestrians", body_tf: bool = True) -> None:
        self.frame_id, self.prefix, self.body_tf = frame_id, "/" + prefix.strip("/"), body_tf
        self._templates: dict[tuple, CdrTemplate] = {}
        self._index: dict[str, int] = {}
        self._named: tuple = ((), (), [])  # the last frame's pedestrian ids, marker ids, joint-state topics
        self.marker_ids = (0, 1)

    def _template(self, key: tuple, build: Callable, size: int | None, msgtype: str) -> CdrTemplate:
        """The template under ``key``: ``build()`` where ``size`` is None, else ``CdrTemplate(build, size, ...)``."""
        if key not in self._templates:
            if len(self._templates) >= self.MAX_TEMPLATES:  # pedestrians come and go: forget old layouts
                self._templates.clear()
            self._templates[key] = build() if size is None else CdrTemplate(build, size, msgtype)
        return self._templates[key]

    def marker_id(self, pid: str) -> int:
        """A stable marker id per pedestrian (``marker_ids = (k, n)``: ids k, k + n, ...: distinct over n encoders)."""
        k, n = self.marker_ids
        return self._index.setdefault(pid, len(self._index)) * n + k

    def encode(self, t: float, states: Sequence) -> list[tuple[str, str, bytes]]:
        """``(topic, msgtype, CDR bytes)`` of ``/tf``, markers, every joint state and the state array.

        ``states``: a ``runtime.StateBatch`` (what ``Simulation.states`` returns), ``PedestrianState``
        objects, or any objects with ``pid``, ``pos (24, 3)``, ``rot (24, 4)``, ``hinge (69,)`` and
        ``hinge_vel (69,)`` (then there is no ``<prefix>/states``).
        """
        out = []
        for topic, msgtype, data in self.encode_parts(t, states):
            if isinstance(data, np.ndarray):
                out += [(tp, msgtype, row.tobytes()) for tp, row in zip(topic, data, strict=True)]
            else:
                out.append((topic, msgtype, data))
        return out

    def encode_parts(self, t: float, states: Sequence) -> list[tuple]:
        """``encode``'s messages, the joint states as one part ``(topics, msgtype, (N, L) uint8 array)``."""
        if not len(states):
            return []
        full = isinstance(states, StateBatch) or hasattr(states[0], "fallen")
        if full:
            states = StateBatch.of(states)
            pids, pos, rot, hinge, hinge_vel = states.pids, states.pos, states.rot, states.hinge, states.hinge_vel
        else:
            pids = [s.pid for s in states]
            pos, rot = np.array([s.pos for s in states]), np.array([s.rot for s in states])
            hinge, hinge_vel = np.array([s.hinge for s in states]), np.array([s.hinge_vel for s in states])
        pids = tuple(pids)
        if self._named[0] != pids:  # the same pedestrians as the frame before: their ids and topics
            self._named = (pids, tuple(self.marker_id(p) for p in pids),
                           [f"{self.prefix}/{pid}/joint_states" for pid in pids])  # fmt: skip
        _, indices, joint_topics = self._named
        bodies = cv.BODY_NAMES if self.body_tf else cv.BODY_NAMES[:1]
        nb = len(bodies)
        tf = self._template(("tf", pids, nb), lambda: tf_template(pids, self.frame_id, bodies), None,
                            "tf2_msgs/msg/TFMessage")  # fmt: skip
        out = [("/tf", tf.msgtype, tf.serialize(np.concatenate([pos[:, :nb], rot[:, :nb]], axis=-1), t))]
        mk = self._template(("markers", pids), lambda: markers_template(pids, self.frame_id, indices), None,
                            "visualization_msgs/msg/MarkerArray")  # fmt: skip
        out.append((f"{self.prefix}/markers", mk.msgtype, mk.serialize(pos, t)))
        js = self._template(("joint_states",), _joint_state_build, 2 * cv.NUM_DOF, "sensor_msgs/msg/JointState")
        q = np.concatenate([hinge, hinge_vel], axis=1)
        out.append((joint_topics, js.msgtype, js.serialize_block(q, t)))
        if full:
            out.append((f"{self.prefix}/states", STATE_ARRAY, self._states(t, states)))
        return out

    def _states(self, t: float, states: StateBatch) -> bytes:
        pids = tuple(states.pids)
        flags = tuple((0 if str(m) == "physics" else 1, bool(f[0]), bool(f[1]), int(f[2]), bool(f[3]), bool(f[4]))
                      for m, f in zip(states.modes, states.flags, strict=True))  # fmt: skip
        # the discrete fields are part of the template's key: they change rarely (a fall, a mode switch)
        tpl = self._template(("states", pids, flags), _states_builder(pids, flags, self.frame_id),
                             STATE_NUMBERS * len(pids), STATE_ARRAY)  # fmt: skip
        values = np.concatenate([states.pos[:, 0], states.rot[:, 0], states.vel, states.angvel, states.numbers],
                                axis=1)  # fmt: skip
        return tpl.serialize(values, t)


class BagRecorder:
    """Write pedestrian frames into ``path`` (a rosbag2 directory; must not exist).

    Args:
        path: the bag directory.
        frame_id: world frame of everything recorded.
        flush_s: simulated seconds between chunk flushes (crash safety).
    """

    def __init__(self, path: str | Path, frame_id: str = "map", flush_s: float = 1.0) -> None:
        self.path = Path(path)
        self.frame_id = frame_id
        self.flush_s = flush_s
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.writer.storage.bio = WriteBehind(self.writer.storage.bio)  # the disk's part on its own thread
        self._conns: dict[str, object] = {}
        self._counts: dict[str, int] = {}
        self._batches: dict[tuple[str, ...], list] = {}  # topics written together: [connection ids, frames]
        self.encoder = FrameEncoder(frame_id)
        self._last_flush = 0.0
        self._closed = False

    # -- low level --------------------------------------------------------------------------------
    def _conn(self, topic: str, msgtype: str):
        if topic not in self._conns:
            msgdef, rihs01 = _definition(msgtype)
            with libyaml_emitter():
                self._conns[topic] = self.writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=rihs01,
                                                                offered_qos_profiles=[topic_qos(topic)])  # fmt: skip
            self._counts[topic] = 0
        return self._conns[topic]

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        self._settle_counts()
        return self._counts

    def _settle_counts(self) -> None:
        """Add the frames counted per batch of topics to the topics' counts."""
        for topics, batch in self._batches.items():
            if batch[1]:
                for tp in topics:
                    self._counts[tp] += batch[1]
                batch[1] = 0

    def write_raw(self, topic: str, msgtype: str, t: float, data: bytes) -> None:
        """Write already serialised CDR bytes."""
        self.writer.write(self._conn(topic, msgtype), round(t * 1e9), data)
        self._counts[topic] += 1

    def write(self, topic: str, msgtype: str, t: float, msg) -> None:
        """Serialise and write one message (any Jazzy or ``pacer_plus`` type)."""
        self.write_raw(topic, msgtype, t, serialize(msg, msgtype))

    # -- pedestrians ------------------------------------------------------------------------------
    def add_static(self, t: float = 0.0) -> None:
        """``/tf_static``: the terrain frame (identity under ``frame_id``)."""
        tr = T["geometry_msgs/msg/TransformStamped"](
            header=_header(t, self.frame_id), child_frame_id="pacer_plus/terrain",
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))  # fmt: skip
        self.write("/tf_static", "tf2_msgs/msg/TFMessage", t, T["tf2_msgs/msg/TFMessage"](transforms=[tr]))

    def add_pedestrian(self, pid: str, t: float, urdf: str, path_xy: np.ndarray,
                       path_z: np.ndarray | None = None) -> None:  # fmt: skip
        """Latched per-pedestrian topics: robot description and trajectory."""
        self.encoder.marker_id(pid)
        string = T["std_msgs/msg/String"](data=urdf)
        self.write(f"/pedestrians/{pid}/robot_description", "std_msgs/msg/String", t, string)
        header = _header(t, self.frame_id)
        poses = []
        for k, (x, y) in enumerate(np.asarray(path_xy, dtype=np.float64)):
            z = 0.0 if path_z is None else float(path_z[k])
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=z),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))  # fmt: skip
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose))
        msg = T["nav_msgs/msg/Path"](header=header, poses=poses)
        self.write(f"/pedestrians/{pid}/path", "nav_msgs/msg/Path", t, msg)

    def write_frame(self, t: float, states: Sequence) -> None:
        """One frame of every pedestrian (``FrameEncoder.encode``'s messages), stamped ``t``.

        Args:
            t: simulation time (s): the stamp and the bag time of every message.
            states: see ``FrameEncoder.encode``.
        """
        stamp_ns = round(t * 1e9)
        for topics, msgtype, data in self.encoder.encode_parts(t, states):
            if not isinstance(data, np.ndarray):  # one message (the joint states come as one block)
                topics, data = [topics], [data]
            key = tuple(topics)
            batch = self._batches.get(key)
            if batch is None:  # a new set of topics (pedestrians came or went): its connections once
                if len(self._batches) >= 64:  # pedestrians come and go: forget old sets
                    self._settle_counts()
                    self._batches.clear()
                batch = self._batches[key] = [[self._conn(tp, msgtype).id for tp in topics], 0]
            append_messages(self.writer, batch[0], stamp_ns, data)
            batch[1] += 1  # counted per batch: a frame of 1,000 joint states is one count
        if t - self._last_flush >= self.flush_s:
            self.flush()
            self._last_flush = t

    def flush(self) -> None:
        """Close the pending MCAP chunk and push it to disk."""
        storage = self.writer.storage
        if storage is not None and storage.chunk.bio.tell():
            close_chunk(storage)
            storage.bio.flush()

    def close(self) -> None:
        """Finish the bag (writes the MCAP summary and ``metadata.yaml``); safe to call twice."""
        if not self._closed:
            self._closed = True
            try:
                with libyaml_emitter():
                    self.writer.close()
            except OSError:  # e.g. a full disk: release the file anyway, the chunks written stay readable
                storage = self.writer.storage
                bio = getattr(storage, "bio", None)
                if bio is not None and not bio.closed:
                    with contextlib.suppress(OSError):
                        bio.close()
                raise

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def repair(path: str | Path, out: str | Path) -> Path:
    """Rebuild a readable bag at ``out`` from a crashed recording's ``.mcap`` (complete chunks).

    The ``mcap`` stream reader scans the file record by record (no summary needed); every message
    whose chunk reached the disk is rewritten with its channel's type and QoS into a fresh bag.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    files = [path] if path.suffix == ".mcap" else sorted(path.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{path}: no .mcap file")
    if Path(out).exists():
        raise FileExistsError(f"{out}: exists already; name a new bag directory")
    rec = BagRecorder(out)
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    try:
        with files[0].open("rb") as f:
            try:
                for r in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                    if isinstance(r, Schema):
                        schemas[r.id] = r.name
                    elif isinstance(r, Channel):
                        channels[r.id] = (r.topic, schemas[r.schema_id])
                    elif isinstance(r, Message) and r.channel_id in channels:
                        topic, msgtype = channels[r.channel_id]
                        rec.write_raw(topic, msgtype, r.log_time / 1e9, r.data)
            except (McapError, EOFError, ValueError):  # the truncated tail
                pass
    finally:
        rec.close()
    return Path(out)
