"""Test-session setup."""

import os

# MuJoCo picks its OpenGL backend when first imported; some test modules import mujoco before
# pacer_plus_core (which sets the same default), so rendering tests depended on collection order.
os.environ.setdefault("MUJOCO_GL", "egl")
