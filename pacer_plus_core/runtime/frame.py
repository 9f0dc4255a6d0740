"""One physics frame of many runtime pedestrians, batched: what the policy observes, the assist.

The same glue as the training environment's step (``env.pedestrian_env``), on per-pedestrian
reference pools: observations from ``env.observations`` and the wrench from
``env.control.assist_wrench``, so a policy runs here exactly as it was trained.
"""

from __future__ import annotations

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env import control
from pacer_plus_core.env.observations import BodyState, compute_observations
from pacer_plus_core.env.pedestrian_env import EnvConfig
from pacer_plus_core.runtime.pedestrian import Pedestrian
from pacer_plus_core.terrain import Terrain


def observe(peds: list[Pedestrian], frames: list[int], goals: list[int], cfg: EnvConfig, terrain: Terrain,
            with_prior: bool) -> np.ndarray:  # fmt: skip
    """Raw observations ``(N, D)``: each pedestrian at plan frame ``frames[i]``, goal at ``goals[i]``."""
    pos, quat = np.array([p.pos for p in peds]), np.array([p.rot for p in peds])
    prev_pos, prev_rot = np.array([p.prev_pos for p in peds]), np.array([p.prev_rot for p in peds])
    dt = cv.CONTROL_DT
    sim = BodyState(pos, quat, (pos - prev_pos) / dt, rot.angular_velocity(prev_rot, quat, dt))
    bodies = [p.pool.body for p in peds]
    ref = BodyState(*(np.array([getattr(b, k)[g] for b, g in zip(bodies, goals, strict=True)])
                      for k in ("pos", "rot", "vel", "angvel")))  # fmt: skip
    mask = np.array([p.pool.content_mask[f] for p, f in zip(peds, frames, strict=True)])
    future = np.array([p.pool.traj_future[f] for p, f in zip(peds, frames, strict=True)])
    preview = None
    if cfg.ref_preview:  # the reference ahead, held at each plan's last frame as in training
        ahead = [p.pool.preview(np.array([f]), cfg.ref_preview) for p, f in zip(peds, frames, strict=True)]
        preview = (np.concatenate([a[0] for a in ahead]), np.concatenate([a[1] for a in ahead]))
    return compute_observations(sim, ref, mask, future, terrain, ref if with_prior else None, preview)


def assist_wrenches(peds: list[Pedestrian], targets: list[int], scale: float, cfg: EnvConfig,
                    helped: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The assist's pelvis force and torque ``(N, 3)`` toward plan frames ``targets``; zero where not ``helped``."""
    if not helped.any():
        return np.zeros((len(peds), 3)), np.zeros((len(peds), 3))
    datas = [p.data for p in peds]
    qvel = np.array([d.qvel[:6] for d in datas])
    quat = np.array([d.xquat[1] for d in datas])
    bodies = [p.pool.body for p in peds]

    def root(name: str) -> np.ndarray:
        return np.array([getattr(b, name)[f, 0] for b, f in zip(bodies, targets, strict=True)])

    force, torque = control.assist_wrench(scale, cfg, np.array([d.xpos[1] for d in datas]), qvel[:, :3], quat,
                                          rot.quat_apply(quat, qvel[:, 3:6]), root("pos"), root("vel"), root("rot"),
                                          root("angvel"))  # fmt: skip
    force[~helped] = 0.0
    torque[~helped] = 0.0
    return force, torque
