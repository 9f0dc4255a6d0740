"""Offscreen rendering of MuJoCo scenes to images (EGL on headless machines, see the package init)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from PIL import Image


def render_frame(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    width: int = 480,
    height: int = 480,
    lookat: tuple[float, float, float] | None = None,
    distance: float = 3.0,
    azimuth: float = 150.0,
    elevation: float = -15.0,
) -> np.ndarray:
    """RGB image ``(height, width, 3) uint8`` of the current state from a free camera.

    Args:
        model, data: the scene; ``data`` must be forwarded (``mj_forward``) already.
        lookat: camera target; defaults to body 1 (the pelvis) at its current position.
        distance, azimuth, elevation: camera orbit (m, degrees).
    """
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = data.xpos[1] if lookat is None else lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, cam)
        return renderer.render().copy()


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB ``uint8`` image (or a horizontal strip of several) as PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(path)
    return path
