"""pacer_plus core: physics-based pedestrian animation (pure Python, never imports rclpy)."""

import os

# MuJoCo chooses its OpenGL backend when it is first imported. Headless machines (CI, servers)
# have EGL through Mesa and no display, so default to it before any submodule imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
