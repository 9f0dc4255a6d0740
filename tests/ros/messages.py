"""ROS messages the rclpy tests and their client process build (light: no project import)."""

import math

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


def path_msg(points, frame: str = "map") -> Path:
    """A ``nav_msgs/Path`` through ``points`` (x, y) in ``frame``, zero stamps (walked at the default speed)."""
    msg = Path(header=Header(frame_id=frame))
    for x, y in points:
        ps = PoseStamped(header=Header(frame_id=frame))
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.w = 1.0
        msg.poses.append(ps)
    return msg


def wave_msg(amplitude: float = 0.5, names=("R_Shoulder_y", "R_Elbow_y")) -> JointTrajectory:
    """A ``trajectory_msgs/JointTrajectory`` swinging ``names`` by ``amplitude`` rad over 1 s."""
    msg = JointTrajectory(joint_names=list(names))
    for k in range(10):
        msg.points.append(JointTrajectoryPoint(positions=[amplitude * math.sin(k)] * len(names),
                                               time_from_start=Duration(sec=0, nanosec=k * 100_000_000)))  # fmt: skip
    return msg
