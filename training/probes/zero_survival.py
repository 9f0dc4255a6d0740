"""Shared by gains.py and feet.py: zero-action survival on the learning-check walk with a model edit."""
import numpy as np
import pacer_plus_core.env.pedestrian_env as pe
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory


def zero_action_survival(edit_model, extra=(), n=32, steps=90):
    """Mean survival (of ``steps``) of ``n`` fixed starts, zero actions, ``edit_model(model)`` applied."""
    orig = pe.scene_model

    def patched(spec, terrain):
        m = orig(spec, terrain)
        edit_model(m)
        return m

    pe.scene_model = patched
    try:
        cfg = override(load_config("cpu", EASY + ["env.assist=0", "env.threads=1"] + list(extra)), "env.masks", WHOLE_BODY)
        terrain = make_terrain("flat")
        walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
        env = pe.PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
    finally:
        pe.scene_model = orig
    starts = np.linspace(0, len(env.pool.hinge) - steps - 3, n).astype(np.int64)
    env.reset(frames=starts)
    alive = np.ones(n, bool)
    surv = np.zeros(n)
    for _ in range(steps):
        r = env.step(np.zeros((n, 69)))
        alive &= r.reason == 0
        surv += alive
    return surv.mean()
