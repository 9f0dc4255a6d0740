"""Probe: does the PD alone hold a training pool's planned standing frames from rest?

Plans 24 seeded 12 s paths with stops (``stop_rate`` 0.3) on a terrain, takes every frame that has
stood still (root under 0.02 m/s) for 1 s with 2 s of plan left, resets a body there at rest and
runs zero residual actions for 2 s (falls only). Session 19: the planner's standing fixes raised
this from 7 of 22 to 11 of 14 on flat ground, 5 of 20 to 7 of 10 on mixed terrain.

    python training/probes/pool_standing.py flat|mixed|curb
"""

import dataclasses
import numpy as np
from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
from pacer_plus_core.env.references import build_pool
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import SamplerConfig
import sys; terrain = make_terrain(sys.argv[1], seed=0)
pool = build_pool(terrain, n_plans=24, duration=12.0, seed=5, content_prob=0.0,
                  sampler=SamplerConfig(duration=12.0, stop_rate=0.3, speed_range=(0.4, 1.6)))
sp = np.linalg.norm(pool.root_vel[:, :2], axis=1)
starts = pool.starts
cand = []
for a, b in zip(starts[:-1], starts[1:]):
    still = sp[a:b] < 0.02
    run = 0
    for k in range(b - a):
        run = run + 1 if still[k] else 0
        if run == 30 and k + 62 < b - a: cand.append(a + k)
cand = np.array(cand)
print("standing frames found", len(cand))
steps = 60
cfg = EnvConfig(num_envs=len(cand), masks=MaskSampler(probs=(("whole", 1.0),), switch_range=(1e6, 1e6 + 1)))
cfg = dataclasses.replace(cfg, termination=dataclasses.replace(cfg.termination, episode_steps=steps + 2,
                          max_joint_error=float("inf"), max_traj_error=float("inf")))
env = PedestrianEnv(cfg, pool=pool, terrain=terrain)
env.reset(frames=cand)
alive = np.ones(len(cand), bool)
for _ in range(steps):
    r = env.step(np.zeros((len(cand), 69)))
    alive &= r.reason == 0
print("PD alone from rest at planned standing frames: up for 2 s in", alive.sum(), "of", len(cand))
