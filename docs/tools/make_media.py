"""Render the README's physics GIFs with the shipped policy and its assist.

    .venv/bin/python docs/tools/make_media.py [curb_wave] [car_hit]

``docs/images/curb_wave.gif``: a physics pedestrian on a curved path over a curb while waving.
``docs/images/car_hit.gif``: a car box driven into a walking pedestrian: the assist lets go at the
first contact and the body takes the hit under pure physics. Prints what each run reported.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, before MuJoCo loads

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.scene import VEHICLE_CLEARANCE, VEHICLE_SIZE
from pacer_plus_core.rendering import render_pedestrian_video
from pacer_plus_core.runtime import Simulation
from pacer_plus_core.runtime.session import default_policy
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory

OUT = Path(__file__).resolve().parents[1] / "images"


def curb_wave() -> dict:
    """``curb_wave.gif``; returns the run's falls and assist figures."""
    sim = Simulation(make_terrain("curb", seed=0), policy=default_policy(), threads=1)
    path = np.array([[-3.0, -3.0], [-1.0, -1.5], [0.0, 0.5], [0.5, 2.5], [2.0, 4.0]])
    sim.add("w", Trajectory.from_waypoints(path, speed=1.0), content="wave with the right hand", parts="right_arm",
            content_start=1.0)  # fmt: skip
    frames, follow = [], []
    for k in range(8 * cv.CONTROL_HZ):
        sim.step()
        s = sim.states()[0]
        if k % 3 == 0:
            frames.append([(sim.model_of("w"), s.qpos)])
            follow.append(s.pos[0])
    render_pedestrian_video(frames, sim.model_of("w"), OUT / "curb_wave.gif", fps=10, follow=follow,
                            camera={"distance": 4.5, "azimuth": 150.0, "elevation": -15.0}, progress=False)  # fmt: skip
    return {"falls": sim.falls, **sim.assist_figures()}


def car_hit() -> dict:
    """``car_hit.gif``; returns when the assist let go, the contacts, falls and assist figures."""
    sim = Simulation("flat", policy=default_policy(), vehicle_slots=1, threads=1)
    sim.add("p", Trajectory.from_waypoints(np.array([[0.0, 0.0], [9.0, 0.0]]), speed=1.2))
    frames, extras, released = [], [], None
    half = np.array(VEHICLE_SIZE) / 2
    for k in range(5 * cv.CONTROL_HZ):
        y = 8.0 - 5.0 * max(0.0, sim.time - 1.9)
        sim.set_vehicles(np.array([[4.2, y, -np.pi / 2]]))
        sim.step()
        s = sim.states()[0]
        if s.assist_released and released is None:
            released = round(sim.time, 3)
        if k % 3 == 0:
            frames.append([(sim.model_of("p"), s.qpos)])
            extras.append(np.array([[mujoco.mjtGeom.mjGEOM_BOX, 4.2, y, VEHICLE_CLEARANCE + half[2], -np.pi / 2,
                                     *half, 0.2, 0.35, 0.8, 1.0]]))  # fmt: skip
    render_pedestrian_video(frames, sim.model_of("p"), OUT / "car_hit.gif", fps=10, extras=extras, progress=False,
                            camera={"lookat": [3.5, -1.0, 0.6], "distance": 8.0, "azimuth": 0.0,
                                    "elevation": -35.0})  # fmt: skip
    return {"released_at_s": released, "vehicle_contacts": sim.vehicle_contacts, "falls": sim.falls,
            **sim.assist_figures()}  # fmt: skip


if __name__ == "__main__":
    import sys

    wanted = sys.argv[1:] or ["curb_wave", "car_hit"]
    print(json.dumps({name: globals()[name]() for name in wanted}, indent=2))
