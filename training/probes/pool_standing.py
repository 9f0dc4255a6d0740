"""Probe: does the PD alone hold a training pool's planned standing frames from rest?

Plans 48 seeded 12 s paths with 3.5-5 s stops (``stop_rate`` 0.3) on a terrain, takes every frame that has
stood still (root under 0.02 m/s) for 1 s and stands on for the next 2 s, resets a body there at rest
and runs zero residual actions for those 2 s (falls only). Numbers in ``training/LOG.md``, session 19.

    python training/probes/pool_standing.py flat|mixed|curb
"""

import dataclasses
import itertools
import sys

import numpy as np

from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
from pacer_plus_core.env.references import build_pool
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import SamplerConfig

STEPS = 60


def main() -> None:
    terrain = make_terrain(sys.argv[1] if len(sys.argv) > 1 else "flat", seed=0)
    pool = build_pool(terrain, n_plans=48, duration=12.0, seed=5, content_prob=0.0,
                      sampler=SamplerConfig(duration=12.0, stop_rate=0.3, stop_duration=(3.5, 5.0), speed_range=(0.4, 1.6)))  # fmt: skip
    speed = np.linalg.norm(pool.root_vel[:, :2], axis=1)
    frames = []
    for a, b in itertools.pairwise(pool.starts):
        run = 0
        for k in range(b - a):
            run = run + 1 if speed[a + k] < 0.02 else 0
            # stood 1 s and stands on for the whole test (a stop that ends asks the PD to walk)
            if run == 30 and k + STEPS + 2 < b - a and (speed[a + k : a + k + STEPS + 2] < 0.02).all():
                frames.append(a + k)
    frames = np.array(frames)
    print("standing frames found", len(frames))
    cfg = EnvConfig(num_envs=len(frames), masks=MaskSampler(probs=(("whole", 1.0),), switch_range=(1e6, 1e6 + 1)))
    term = dataclasses.replace(cfg.termination, episode_steps=STEPS + 2, max_joint_error=float("inf"),
                               max_traj_error=float("inf"))  # fmt: skip
    env = PedestrianEnv(dataclasses.replace(cfg, termination=term), pool=pool, terrain=terrain)
    env.reset(frames=frames)
    alive = np.ones(len(frames), dtype=bool)
    for _ in range(STEPS):
        alive &= env.step(np.zeros((len(frames), 69))).reason == 0
    print(f"PD alone from rest at planned standing frames: up for 2 s in {alive.sum()} of {len(frames)}")


if __name__ == "__main__":
    main()
