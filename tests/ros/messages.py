"""ROS messages the rclpy tests and their client process build (light: no project import)."""

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header


def path_msg(points, frame: str = "map") -> Path:
    """A ``nav_msgs/Path`` through ``points`` (x, y) in ``frame``, zero stamps (walked at the default speed)."""
    msg = Path(header=Header(frame_id=frame))
    for x, y in points:
        ps = PoseStamped(header=Header(frame_id=frame))
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.w = 1.0
        msg.poses.append(ps)
    return msg
