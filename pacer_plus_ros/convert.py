"""Message ↔ core conversions, duck-typed (rclpy messages and rosbags' message classes both work).

Inputs are validated here and rejected with ``MessageError`` (a ``ValueError``) whose text the node
logs as a warning: empty or NaN paths, unknown frames, unknown joint names, mismatched array
lengths, non-increasing times.
"""

from __future__ import annotations

import math

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.trajectory import Trajectory


class MessageError(ValueError):
    """A malformed input message (the text says which field and why)."""


def _stamp_s(stamp) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _check_frame(frame_id: str, expected: str, what: str) -> None:
    if frame_id not in ("", expected):
        raise MessageError(f"{what}: unknown frame {frame_id!r} (this node works in {expected!r})")


def path_to_trajectory(msg, frame_id: str, speed: float) -> Trajectory:
    """A ``nav_msgs/Path`` as a ``Trajectory``.

    Stamps: when every pose has a zero stamp the pedestrian walks at ``speed``; otherwise the stamps
    are arrival times (relative to the first pose; a repeated point with a later stamp is a stop).
    """
    _check_frame(msg.header.frame_id, frame_id, "path")
    if len(msg.poses) == 0:
        raise MessageError("path: no poses (an empty path)")
    for i, ps in enumerate(msg.poses):
        _check_frame(ps.header.frame_id, frame_id, f"path pose {i}")
    pts = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msg.poses], dtype=np.float64)
    if not np.all(np.isfinite(pts)):
        raise MessageError("path: NaN or infinite coordinates")
    stamps = np.array([_stamp_s(ps.header.stamp) for ps in msg.poses])
    try:
        if np.any(stamps != 0.0) and len(pts) > 1:
            return Trajectory.from_waypoints(pts, times=stamps - stamps[0])
        return Trajectory.from_waypoints(pts, speed=speed)
    except ValueError as exc:
        raise MessageError(f"path: {exc}") from None


def joint_trajectory_to_clip(msg) -> tuple[MotionClip, tuple[str, ...]]:
    """A ``trajectory_msgs/JointTrajectory`` as content: the clip and the names it drives (the mask).

    ``joint_names`` are hinge names (``R_Elbow_y``) or body names (``R_Elbow``, then each point
    carries three angles x, y, z for it). Joints not named keep the rest pose in the clip and are
    masked out. Times come from ``time_from_start`` (strictly increasing; one point = a held pose).
    """
    track = joint_trajectory_track(msg)
    return track.clip(), track.bodies


def joint_trajectory_track(msg) -> mc.HingeTrack:
    """``joint_trajectory_to_clip``'s checks, without making the clip (``HingeTrack.clip``: where it is planned)."""
    names = list(msg.joint_names)
    if not names:
        raise MessageError("motion: no joint_names")
    if len(set(names)) != len(names):
        raise MessageError("motion: repeated joint names")
    columns: list[int] = []
    unknown = []
    for n in names:
        if n in cv.JOINT_NAMES:
            columns.append(cv.JOINT_NAMES.index(n))
        elif n in cv.BODY_INDEX and cv.BODY_INDEX[n] > 0:
            base = cv.JOINT_NAMES.index(f"{n}_x")
            columns += [base, base + 1, base + 2]
        else:
            unknown.append(n)
    if unknown:
        raise MessageError(f"motion: unknown joint names {unknown} (valid: <Body>_x/_y/_z or <Body>, e.g. R_Elbow_y)")
    if len(msg.points) == 0:
        raise MessageError("motion: no points")
    angles = np.zeros((len(msg.points), len(columns)))
    times = np.zeros(len(msg.points))
    for k, pt in enumerate(msg.points):
        pos = np.asarray(pt.positions, dtype=np.float64)
        if len(pos) != len(columns):
            raise MessageError(f"motion: point {k} has {len(pos)} positions for {len(columns)} joint angles")
        if not np.all(np.isfinite(pos)):
            raise MessageError(f"motion: point {k} has NaN or infinite positions")
        angles[k] = pos
        d = pt.time_from_start
        times[k] = float(d.sec) + 1e-9 * float(d.nanosec)
    if len(times) > 1 and not np.all(np.diff(times) > 0):
        raise MessageError("motion: time_from_start must increase strictly")
    bodies = tuple(sorted({cv.BODY_NAMES[1 + c // 3] for c in columns}, key=cv.BODY_INDEX.get))
    return mc.HingeTrack(tuple(columns), angles, times, bodies)


def command_fields(msg, frame_id: str, defaults: dict) -> dict:
    """The ``Simulation.add`` / ``update`` arguments of a ``PedestrianCommand`` (validated)."""
    pid = str(msg.id)
    if not pid or any(c in pid for c in " /"):
        raise MessageError(f"command: id {pid!r} must be non-empty without spaces or '/'")
    out: dict = {"pid": pid}
    speed = float(msg.speed) if msg.speed > 0 else defaults["speed"]
    if not math.isfinite(speed):
        raise MessageError("command: speed is not finite")
    if len(msg.path.poses):
        out["trajectory"] = path_to_trajectory(msg.path, frame_id, speed)
    for name in ("height", "mass", "start_delay"):
        if not math.isfinite(float(getattr(msg, name))):
            raise MessageError(f"command: {name} is not finite")
    out["height"] = float(msg.height) or defaults["height"]
    out["mass"] = float(msg.mass) or defaults["mass"]
    out["sex"] = str(msg.sex) or defaults["sex"]
    out["content"] = str(msg.content) or None
    joints = tuple(msg.joints)
    if joints:
        try:
            cv.bodies_from_names(list(joints))
        except ValueError as exc:
            raise MessageError(f"command: joints: {exc}") from None
    if msg.parts and not joints:
        try:
            cv.body_part_mask(str(msg.parts))
        except ValueError as exc:
            raise MessageError(f"command: parts: {exc}") from None
    out["parts"] = joints or (str(msg.parts) or None)
    if msg.mode not in ("", "physics", "kinematic"):
        raise MessageError(f"command: mode {msg.mode!r} (valid: physics, kinematic)")
    out["mode"] = str(msg.mode) or None
    out["start_delay"] = max(0.0, float(msg.start_delay))
    return out
