"""Zero-action survival on the learning-check walk with scaled PD gains (kd/kp kept)."""
import sys, numpy as np
import pacer_plus_core.env.pedestrian_env as pe
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory

orig = pe.scene_model
def run(scale, dscale=1.0, extra=()):
    def patched(spec, terrain):
        m = orig(spec, terrain)
        dof = m.jnt_dofadr[m.actuator_trnid[:, 0]]
        m.actuator_gainprm[:, 0] *= scale
        m.actuator_biasprm[:, 1] *= scale
        m.dof_damping[dof] *= scale * dscale
        return m
    pe.scene_model = patched
    cfg = override(load_config("cpu", EASY + ["env.assist=0", "env.threads=1"] + list(extra)), "env.masks", WHOLE_BODY)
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
for s, d in [(0.5, 1), (0.75, 1), (1.0, 1), (0.5, 2), (1.0, 2), (1.0, 0.5)]:
    print(s, d, run(s, d), flush=True)
