"""The node's message conversions, without ROS: rosbags' Jazzy message classes stand in for rclpy's."""

import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core.recording.bag import typestore
from pacer_plus_ros.convert import MessageError, command_fields, joint_trajectory_to_clip, path_to_trajectory

T = typestore().types


def _path(points, frame="map", stamps=None):
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=frame)
    poses = []
    for i, (x, y) in enumerate(points):
        sec = 0 if stamps is None else int(stamps[i])
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=0), frame_id=frame)
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                           orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
        poses.append(T["geometry_msgs/msg/PoseStamped"](header=h, pose=pose))
    return T["nav_msgs/msg/Path"](header=header, poses=poses)


def _jt(names, rows, times):
    pts = [T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.asarray(r, dtype=float), velocities=np.zeros(0), accelerations=np.zeros(0), effort=np.zeros(0),
        time_from_start=T["builtin_interfaces/msg/Duration"](sec=int(t), nanosec=round((t % 1) * 1e9)))
        for r, t in zip(rows, times, strict=True)]  # fmt: skip
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
    return T["trajectory_msgs/msg/JointTrajectory"](header=header, joint_names=names, points=pts)


def test_path_speed_and_stamps():
    traj = path_to_trajectory(_path([(0, 0), (3, 0)]), "map", 1.5)
    assert traj.duration == pytest.approx(2.0, rel=1e-6)
    timed = path_to_trajectory(_path([(0, 0), (2, 0), (2, 0), (4, 0)], stamps=[10, 12, 15, 17]), "map", 1.0)
    assert timed.duration == pytest.approx(7.0)  # relative to the first stamp; a stop from 2 to 5 s
    assert path_to_trajectory(_path([(1, 2)]), "map", 1.0).points.shape == (1, 2)  # standing


@pytest.mark.parametrize("msg, text", [
    (_path([]), "empty"),
    (_path([(0, 0), (float("nan"), 1)]), "NaN"),
    (_path([(0, 0), (1, 0)], frame="odom"), "unknown frame"),
])  # fmt: skip
def test_bad_paths_are_rejected(msg, text):
    with pytest.raises(MessageError, match=text):
        path_to_trajectory(msg, "map", 1.0)


def test_joint_trajectory_to_clip():
    names = ["R_Shoulder_y", "R_Elbow"]  # one hinge and one whole joint (x, y, z)
    rows = [[0.0, 0.0, 0.5, 0.0], [1.0, 0.0, 1.0, 0.0], [0.5, 0.0, 0.5, 0.0]]
    clip, bodies = joint_trajectory_to_clip(_jt(names, rows, [0.0, 0.5, 1.0]))
    assert bodies == ("R_Shoulder", "R_Elbow") and clip.fps == cv.CONTROL_HZ and clip.num_frames == 31
    assert clip.mask[:, cv.BODY_INDEX["R_Elbow"]].all() and not clip.mask[:, cv.BODY_INDEX["L_Elbow"]].any()
    from pacer_plus_core.motion.clip import hinge_angles

    h = hinge_angles(clip)
    assert h[15, cv.JOINT_NAMES.index("R_Shoulder_y")] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("names, rows, times, text", [
    (["Tail_x"], [[0.0]], [0.0], "unknown joint"),
    (["R_Elbow_y", "R_Knee_x"], [[0.0]], [0.0], "1 positions for 2"),
    (["R_Elbow_y"], [[float("nan")]], [0.0], "NaN"),
    (["R_Elbow_y"], [[0.0], [0.1]], [0.5, 0.5], "increase"),
    ([], [], [], "no joint_names"),
])  # fmt: skip
def test_bad_joint_trajectories_are_rejected(names, rows, times, text):
    with pytest.raises(MessageError, match=text):
        joint_trajectory_to_clip(_jt(names, rows, times))


def test_command_fields():
    cmd = T["pacer_plus/msg/PedestrianCommand"](
        action=0, id="ann", height=1.6, mass=0.0, sex="female", path=_path([(0, 0), (4, 0)]), speed=0.0,
        content="wave_right", parts="", joints=["R_Elbow", "R_Wrist"], start_delay=1.0, mode="kinematic")  # fmt: skip
    f = command_fields(cmd, "map", {"speed": 1.0, "height": 1.72, "mass": 68.0, "sex": "male"})
    assert f["pid"] == "ann" and f["height"] == 1.6 and f["mass"] == 68.0 and f["sex"] == "female"
    assert f["parts"] == ("R_Elbow", "R_Wrist") and f["mode"] == "kinematic" and f["trajectory"].duration == 4.0
    bad = T["pacer_plus/msg/PedestrianCommand"](
        action=0, id="a b", height=0.0, mass=0.0, sex="", path=_path([]), speed=0.0, content="", parts="",
        joints=[], start_delay=0.0, mode="")  # fmt: skip
    with pytest.raises(MessageError, match="id"):
        command_fields(bad, "map", {"speed": 1.0, "height": 1.72, "mass": 68.0, "sex": "male"})
