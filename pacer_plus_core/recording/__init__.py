"""Recording pedestrians to rosbag2 (MCAP storage) without ROS, with ``rosbags``."""

from pacer_plus_core.recording.bag import BagRecorder

__all__ = ["BagRecorder"]
