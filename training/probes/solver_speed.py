"""Probe: physics cost and policy survival under other MuJoCo solver settings (session 7).

Runs one policy deterministically from the same 32 pool starts for 150 steps in the environment
with the model's options changed after compiling (Newton as shipped, PGS, CG, Newton without
body-body contacts), alternating the variants over ``ROUNDS`` rounds, and prints the physics
seconds per 1,000 environment steps (best round) and the survival.

    python training/probes/solver_speed.py CONFIG POLICY [ROUNDS]
"""

import dataclasses
import sys

import mujoco
import numpy as np

from pacer_plus_core.env import pedestrian_env as pe
from pacer_plus_core.env.scene import TERRAIN_GEOM
from pacer_plus_core.policy import Policy
from pacer_plus_core.training.config import load_config, override

ORIGINAL = pe.scene_model


def variant(name):
    def build(*args, **kwargs):
        m = ORIGINAL(*args, **kwargs)
        if name == "pgs":
            m.opt.solver = mujoco.mjtSolver.mjSOL_PGS
        elif name == "cg":
            m.opt.solver = mujoco.mjtSolver.mjSOL_CG
        elif name == "no_self_contact":
            ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TERRAIN_GEOM)
            body = np.arange(m.ngeom) != ground
            m.geom_contype[body] = 2
            m.geom_conaffinity[body] = 1
        return m

    return build


def run(cfg, policy, pool, terrain, starts, name):
    pe.scene_model = variant(name)
    try:
        env = pe.PedestrianEnv(cfg, pool=pool, terrain=terrain)
    finally:
        pe.scene_model = ORIGINAL
    env.assist_scale = 0.0
    obs = env.reset(frames=starts)
    alive = np.ones(len(starts), dtype=bool)
    survived = np.zeros(len(starts))
    env.timing["physics"] = 0.0
    for _ in range(150):
        r = env.step(policy(obs))
        alive &= ~(r.terminated | r.truncated)
        survived += alive
        obs = r.obs
    return env.timing["physics"] / (150 * len(starts)) * 1000.0, float(survived.mean())


def main():
    cfg = load_config(sys.argv[1], ["env.threads=1", "env.num_envs=32"])
    policy = Policy(sys.argv[2])
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    env_cfg = dataclasses.replace(override(cfg.env, "num_envs", 32), **policy.env_overrides())
    base = pe.PedestrianEnv(env_cfg)
    pool, terrain = base.pool, base.terrain
    rng = np.random.default_rng(0)
    plans = rng.integers(pool.num_plans, size=32)
    room = pool.starts[plans + 1] - pool.starts[plans] - 153
    starts = (pool.starts[plans] + rng.random(32) * room).astype(np.int64)
    names = ("newton", "pgs", "cg", "no_self_contact")
    cost = {n: [] for n in names}
    surv = {}
    for _ in range(rounds):
        for n in names:
            c, s = run(env_cfg, policy, pool, terrain, starts, n)
            cost[n].append(c)
            surv[n] = s
    ref = min(cost["newton"])
    for n in names:
        print(f"{n:16s} physics {min(cost[n]):.3f} s per 1,000 env steps ({ref / min(cost[n]):.2f}x Newton), "
              f"survival {surv[n]:.1f} of 150")  # fmt: skip


if __name__ == "__main__":
    main()
