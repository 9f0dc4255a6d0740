"""Zero-action survival on the learning-check walk with foot-geometry variants."""
import sys, numpy as np, mujoco
import pacer_plus_core.env.pedestrian_env as pe
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory
orig = pe.scene_model
def run(variant):
    def patched(spec, terrain):
        m = orig(spec, terrain)
        for g in range(m.ngeom):
            b = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or ""
            if variant == "no_toe_contact" and "Toe" in b:
                m.geom_contype[g] = 0; m.geom_conaffinity[g] = 0
            if variant == "toe_lower_friction" and "Toe" in b:
                m.geom_friction[g, 0] = 0.3
            if variant == "foot_friction_0.6" and ("Toe" in b or "Ankle" in b):
                m.geom_friction[g, 0] = 0.6
            if variant == "short_heel" and "Ankle" in b and m.geom_type[g] == 6:
                m.geom_size[g, 0] *= 0.8; m.geom_pos[g, 0] += 0.02
        return m
    pe.scene_model = patched
    cfg = override(load_config("cpu", EASY + ["env.assist=0", "env.threads=1"]), "env.masks", WHOLE_BODY)
    terrain = make_terrain("flat")
    walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
    env = pe.PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
    starts = np.linspace(0, len(env.pool.hinge) - 93, 32).astype(np.int64)
    env.reset(frames=starts)
    alive = np.ones(32, bool); surv = np.zeros(32)
    for t in range(90):
        r = env.step(np.zeros((32, 69)))
        alive &= r.reason == 0
        surv += alive
    pe.scene_model = orig
    return surv.mean()
for v in ["none", "no_toe_contact", "toe_lower_friction", "foot_friction_0.6", "short_heel"]:
    print(v, run(v), flush=True)
