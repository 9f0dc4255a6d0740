"""A MuJoCo scene: one pedestrian body on a terrain height field."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from pacer_plus_core.humanoid.body import BodySpec
from pacer_plus_core.humanoid.mjcf import FRICTION, PhysicsConfig, to_mjcf
from pacer_plus_core.terrain import Terrain, hfield_arrays

TERRAIN_GEOM = "terrain"


VEHICLE_SIZE = (4.5, 1.8, 1.4)
"""Length, width, height of the vehicle boxes (m): one passenger-car size for every slot."""
VEHICLE_CLEARANCE = 0.15
PARKED = (0.0, 0.0, -50.0)


def scene_model(spec: BodySpec, terrain: Terrain, vehicles: int = 0,
                physics: PhysicsConfig | None = None) -> mujoco.MjModel:  # fmt: skip
    """Compile the body with the terrain as a height field (the body's own floor is left out).

    Args:
        physics: physics rate and contact stiffness of body, ground and vehicles (default
            ``PhysicsConfig()``).
        vehicles: mocap box bodies ``vehicle_0`` ... appended after the humanoid (kinematic cars the
            caller places; contacts with the body are simulated), parked far below the ground.
    """
    root = ET.fromstring(to_mjcf(spec, floor=False, physics=physics))
    data, top = hfield_arrays(terrain)
    nrow, ncol = data.shape
    sx, sy = terrain.size
    asset = root.find("asset")
    if asset is None:
        asset = ET.Element("asset")
        root.insert(3, asset)
    # what a render shows (a sky, even light); nothing here touches the dynamics
    ET.SubElement(asset, "texture", {"name": "sky", "type": "skybox", "builtin": "gradient", "rgb1": "0.55 0.7 0.88",
                                     "rgb2": "0.93 0.95 0.98", "width": "256", "height": "1536"})  # fmt: skip
    visual = root.find("visual")
    if visual is None:
        visual = ET.Element("visual")
        root.insert(3, visual)
    ET.SubElement(visual, "global", {"offwidth": "1920", "offheight": "1080"})  # videos up to 1920 x 1080
    ET.SubElement(visual, "headlight", {"ambient": "0.45 0.45 0.45", "diffuse": "0.5 0.5 0.5",
                                        "specular": "0.1 0.1 0.1"})  # fmt: skip
    ET.SubElement(asset, "texture", {"name": "grid", "type": "2d", "builtin": "checker", "width": "256",
                                     "height": "256", "rgb1": "0.62 0.63 0.66", "rgb2": "0.5 0.52 0.55"})
    ET.SubElement(asset, "material", {"name": "ground", "texture": "grid", "texrepeat": f"{sx / 2:.6g} {sy / 2:.6g}",
                                      "texuniform": "false"})  # fmt: skip
    ET.SubElement(asset, "hfield", {"name": "ground", "nrow": str(nrow), "ncol": str(ncol),
                                    "size": f"{sx / 2:.6g} {sy / 2:.6g} {top:.6g} 0.5"})  # fmt: skip
    world = root.find("worldbody")
    assert world is not None
    ET.SubElement(world, "light", {"name": "sun", "pos": "0 0 6", "dir": "0.3 0.2 -1", "directional": "true"})
    cx, cy = terrain.origin[0] + sx / 2, terrain.origin[1] + sy / 2
    world.insert(0, ET.Element("geom", {"name": TERRAIN_GEOM, "type": "hfield", "hfield": "ground",
                                        "pos": f"{cx:.6g} {cy:.6g} 0", "material": "ground",
                                        "friction": " ".join(f"{f:g}" for f in FRICTION)}))  # fmt: skip
    half = " ".join(f"{v / 2:.6g}" for v in VEHICLE_SIZE)
    for k in range(vehicles):
        body = ET.SubElement(world, "body", {"name": f"vehicle_{k}", "mocap": "true",
                                             "pos": " ".join(f"{v:g}" for v in PARKED)})  # fmt: skip
        ET.SubElement(body, "geom", {"name": f"vehicle_{k}", "type": "box", "size": half, "rgba": "0.2 0.35 0.8 1"})
    model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    model.hfield_data[:] = data.reshape(-1)
    return model


def ray_height(model: mujoco.MjModel, data: mujoco.MjData, xy: np.ndarray) -> np.ndarray:
    """Ground height under world points by ray casting onto the terrain geom (for tests)."""
    out = np.empty(len(xy))
    geomid = np.zeros(1, dtype=np.int32)
    terrain = model.geom(TERRAIN_GEOM).id
    group = np.zeros(6, dtype=np.uint8)
    group[model.geom_group[terrain]] = 1
    for k, (x, y) in enumerate(xy):
        d = mujoco.mj_ray(model, data, np.array([x, y, 10.0]), np.array([0.0, 0.0, -1.0]), group, 1, -1, geomid)
        out[k] = 10.0 - d if geomid[0] == terrain else np.nan
    return out
