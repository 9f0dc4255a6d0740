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


def render_clip(
    clip,
    frames: list[int] | None = None,
    *,
    model: mujoco.MjModel | None = None,
    size: int = 320,
    azimuth: float = 120.0,
    distance: float = 3.0,
    follow: bool = True,
    lookat_z: float = 0.9,
) -> np.ndarray:
    """A horizontal strip of kinematic frames of a motion clip on the default body.

    Args:
        clip: a ``MotionClip``.
        frames: frame indices (default: 6 evenly spaced).
        model: the humanoid model to pose (default body when None).
        size: pixel size of each square frame.
        azimuth, distance: camera orbit (deg, m).
        follow: keep the camera on the pelvis (else fixed on the first frame's pelvis).
        lookat_z: camera target height (m).
    """
    from pacer_plus_core.humanoid import build_humanoid
    from pacer_plus_core.motion.clip import to_qpos

    model = model or build_humanoid().model
    data = mujoco.MjData(model)
    qpos = to_qpos(clip)
    frames = frames if frames is not None else np.linspace(0, clip.num_frames - 1, 6).astype(int).tolist()
    images = []
    anchor = None
    for f in frames:
        data.qpos[:] = qpos[f]
        mujoco.mj_forward(model, data)
        target = (data.xpos[1][0], data.xpos[1][1], lookat_z)
        anchor = target if follow or anchor is None else anchor
        images.append(render_frame(model, data, width=size, height=size, lookat=anchor,
                                   azimuth=azimuth, distance=distance, elevation=-10.0))
    return np.concatenate(images, axis=1)


def render_many(
    model: mujoco.MjModel,
    datas: list[mujoco.MjData],
    *,
    width: int = 960,
    height: int = 540,
    lookat: tuple[float, float, float] = (0.0, 0.0, 0.5),
    distance: float = 12.0,
    azimuth: float = 135.0,
    elevation: float = -30.0,
) -> np.ndarray:
    """One image of several simulations of the same model (e.g. all pedestrians of a batch).

    The first data draws the static world; the others add their bodies' geoms only.
    """
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    with mujoco.Renderer(model, height, width, max_geom=20000) as renderer:
        return draw_many(renderer, model, datas, cam)


def draw_many(renderer: mujoco.Renderer, model: mujoco.MjModel, datas: list[mujoco.MjData],
              cam: mujoco.MjvCamera) -> np.ndarray:  # fmt: skip
    """Render several simulations with an existing renderer (reuse it across video frames)."""
    opt, pert = mujoco.MjvOption(), mujoco.MjvPerturb()
    renderer.update_scene(datas[0], cam)
    for d in datas[1:]:
        mujoco.mjv_addGeoms(model, d, opt, pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, renderer.scene)
    return renderer.render().copy()


def _add_shapes(scn: mujoco.MjvScene, shapes: np.ndarray) -> None:
    """Append ``(K, 12)`` shapes (see ``render_pedestrian_video``) to a scene, as many as fit."""
    for row in np.asarray(shapes, dtype=np.float64).reshape(-1, 12):
        if scn.ngeom >= scn.maxgeom:
            return
        c, s = np.cos(row[4]), np.sin(row[4])
        mat = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).reshape(-1)
        mujoco.mjv_initGeom(scn.geoms[scn.ngeom], int(row[0]), row[5:8], row[1:4], mat, row[8:12].astype(np.float32))
        scn.ngeom += 1


def render_pedestrian_video(frames: list[list[tuple[mujoco.MjModel, np.ndarray]]], scene: mujoco.MjModel,
                            path: str | Path, fps: float, camera: dict | None = None,
                            follow: list[np.ndarray | None] | None = None, size: tuple[int, int] = (360, 640),
                            progress: bool = True, extras: list[np.ndarray] | None = None) -> Path:  # fmt: skip
    """Render recorded pedestrian poses to an MP4 (``imageio-ffmpeg``) or a GIF (Pillow).

    Args:
        frames: per video frame, ``(model, qpos)`` of every pedestrian (models may differ by body).
        scene: the model whose static geometry (terrain) is drawn; its own humanoid is hidden.
        path: ``.mp4`` or ``.gif``.
        fps: frames per second of the video.
        camera: ``{"lookat": [x, y, z], "distance", "azimuth", "elevation"}`` for a fixed camera.
        follow: per frame a point the camera looks at (a following camera), or None entries.
        size: (height, width) in pixels.
        progress: show a progress bar on stderr.
        extras: per frame ``(K, 12)`` simple shapes drawn beside the pedestrians (cars, SUMO
            pedestrians): geom type (``mujoco.mjtGeom``), centre xyz, yaw, size (MuJoCo's half sizes), rgba.
    """
    from tqdm import tqdm

    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"{path}: video must be .mp4 or .gif")
    camera = camera or {}
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = camera.get("lookat", (0.0, 0.0, 0.8))
    cam.distance = float(camera.get("distance", 6.0 if follow else 12.0))
    cam.azimuth, cam.elevation = float(camera.get("azimuth", 120.0)), float(camera.get("elevation", -22.0))
    scene.vis.quality.shadowsize = 0  # software GL: shadows cost most of the frame time
    # clip planes scale with the model's extent: a 400 m town put the near plane 6 m from the camera
    # (the ground under a following camera was cut off as a black band)
    scene.vis.map.znear = min(float(scene.vis.map.znear), 0.05 / scene.stat.extent)
    scene.vis.map.zfar = min(float(scene.vis.map.zfar), max(500.0 / scene.stat.extent, 2.0 * scene.vis.map.znear))
    hidden = mujoco.MjData(scene)
    hidden.qpos[2] = -100.0  # the scene model's own humanoid, out of sight
    mujoco.mj_kinematics(scene, hidden)
    datas: dict[int, mujoco.MjData] = {}
    opt, pert = mujoco.MjvOption(), mujoco.MjvPerturb()
    images = []
    path.parent.mkdir(parents=True, exist_ok=True)
    with mujoco.Renderer(scene, size[0], size[1], max_geom=40000) as renderer:
        for k, items in enumerate(tqdm(frames, desc=f"render {path.name}", unit="frame", disable=not progress)):
            if follow is not None and follow[k] is not None:
                target = np.asarray(follow[k], dtype=np.float64)
                cam.lookat[:] = 0.9 * np.asarray(cam.lookat) + 0.1 * target if k else target
            renderer.update_scene(hidden, cam)
            for model, qpos in items:
                d = datas.setdefault(id(model), mujoco.MjData(model))
                d.qpos[:] = qpos
                mujoco.mj_kinematics(model, d)
                mujoco.mjv_addGeoms(model, d, opt, pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, renderer.scene)
            if extras is not None:
                _add_shapes(renderer.scene, extras[k])
            images.append(renderer.render().copy())
    if path.suffix.lower() == ".gif":
        pil = [Image.fromarray(im) for im in images]
        pil[0].save(path, save_all=True, append_images=pil[1:], duration=round(1000 / fps), loop=0)
    else:
        import imageio.v2 as imageio

        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8) as w:
            for im in images:
                w.append_data(im)
    return path
