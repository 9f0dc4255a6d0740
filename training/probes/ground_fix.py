"""Zero-action survival after putting the reference's lowest foot point on the ground each frame."""
import sys, numpy as np, mujoco
from scipy.ndimage import uniform_filter1d
from pacer_plus_core import conventions as cv
from pacer_plus_core.env import control
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid.body import design_body, BodyParams
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.trajectory import Trajectory
mode = sys.argv[1]
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
pool = pool_from_plans([walk])
m = scene_model(design_body(BodyParams()), terrain)
d = mujoco.MjData(m)
qpos, _ = control.reference_qpos_qvel(pool, np.arange(len(pool.hinge)), m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
foot = [g for g in range(m.ngeom) if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) in ("L_Ankle", "R_Ankle", "L_Toe", "R_Toe")]
low = []
for f in range(len(qpos)):
    d.qpos[:] = qpos[f]; mujoco.mj_kinematics(m, d)
    low.append(min((d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3) @ (np.array([a, b, -1]) * m.geom_size[g]))[2] for g in foot for a in (-1, 1) for b in (-1, 1)))
low = np.array(low)
if mode != "none":
    corr = uniform_filter1d(low, int(mode)) if mode.isdigit() else low
    pool.body.pos[..., 2] -= corr[:, None]
    dz = np.gradient(corr) / cv.CONTROL_DT
    pool.body.vel[..., 2] -= dz[:, None]
    pool.root_vel[:, 2] -= dz
cfg = override(load_config("cpu", EASY + ["env.assist=0", "env.threads=1"]), "env.masks", WHOLE_BODY)
env = PedestrianEnv(cfg.env, pool=pool, terrain=terrain)
starts = np.linspace(0, len(env.pool.hinge) - 93, 32).astype(np.int64)
env.reset(frames=starts)
alive = np.ones(32, bool); surv = np.zeros(32)
for t in range(90):
    r = env.step(np.zeros((32, 69)))
    alive &= r.reason == 0; surv += alive
print(mode, "zero-action survival", surv.mean(), "min", surv.min())
