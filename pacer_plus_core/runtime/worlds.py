"""The MuJoCo worlds of a runtime's physics pedestrians: one scene model per body shape, stepped in threads."""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env import control
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.humanoid.mjcf import PhysicsConfig
from pacer_plus_core.runtime.pedestrian import Pedestrian
from pacer_plus_core.terrain import Terrain


class Worlds:
    """Scene models per body shape (shared; copied per pedestrian where vehicle boxes are resized).

    Args:
        terrain: the ground of every world.
        physics: the physics the policy was trained with (rate, substeps, contacts, solver).
        vehicle_slots: car boxes in each world (``runtime.vehicles``).
        threads: worker threads for ``step`` (MuJoCo releases the GIL).
    """

    def __init__(self, terrain: Terrain, physics: PhysicsConfig, vehicle_slots: int, threads: int) -> None:
        self.terrain = terrain
        self.physics = physics
        self.vehicle_slots = vehicle_slots
        self.threads = max(1, threads)
        self._pool = ThreadPoolExecutor(max_workers=self.threads) if self.threads > 1 else None
        self._models: dict[BodyParams, tuple[mujoco.MjModel, np.ndarray, np.ndarray, np.ndarray, float]] = {}

    def model(self, body: BodyParams) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray, np.ndarray, float]:
        """``(model, ctrl low, ctrl high, kd / kp, body weight N)`` of a body shape (built once)."""
        if body not in self._models:
            design = design_body(body)
            model = scene_model(design, self.terrain, vehicles=self.vehicle_slots, physics=self.physics)
            lo, hi = model.actuator_ctrlrange[:, 0].copy(), model.actuator_ctrlrange[:, 1].copy()
            self._models[body] = (model, lo, hi, control.kd_over_kp(model), design.total_mass * -cv.GRAVITY[2])
        return self._models[body]

    def weight(self, body: BodyParams) -> float:
        """Body weight of a body shape (N): the unit of the assist's disclosed share."""
        return self.model(body)[4]

    def init(self, p: Pedestrian, f: int) -> None:
        """Start ``p``'s physics from its reference's pose and velocities at plan frame ``f``."""
        shared, lo, hi, _, _ = self.model(p.body)
        if p.model is None:  # vehicle boxes are resized per pedestrian world, so those worlds get a copy
            p.model = copy.copy(shared) if self.vehicle_slots else shared
        model = p.model
        d = p.data or mujoco.MjData(model)
        mujoco.mj_resetData(model, d)
        qpos, qvel = control.reference_qpos_qvel(p.pool, np.array([f]), lo, hi)
        d.qpos[:], d.qvel[:] = qpos[0], qvel[0]
        d.ctrl[:] = qpos[0, 7:]
        mujoco.mj_forward(model, d)
        p.data = d
        p.pos, p.rot = d.xpos[1 : 1 + cv.NUM_BODIES].copy(), d.xquat[1 : 1 + cv.NUM_BODIES].copy()

    def step(self, peds: list[Pedestrian]) -> None:
        """One control frame of physics for each pedestrian (``physics.substeps`` MuJoCo steps)."""
        substeps = self.physics.substeps

        def run(chunk):
            for p in chunk:
                mujoco.mj_step(p.model, p.data, nstep=substeps)
                # mj_step leaves xpos / xquat at the last substep's start; the policy was trained on
                # the poses of the state reached (the training batch steps to mjSTAGE_VEL)
                mujoco.mj_kinematics(p.model, p.data)

        if self._pool is None or len(peds) < 2 * self.threads:
            run(peds)
            return
        chunks = [peds[i :: self.threads] for i in range(self.threads)]
        list(self._pool.map(run, chunks))

    def close(self) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
