import numpy as np, mujoco, sys
from pacer_plus_core import conventions as cv
from pacer_plus_core.env import control
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid.body import design_body, BodyParams
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
pool = pool_from_plans([walk])
m = scene_model(design_body(BodyParams()), terrain)
d = mujoco.MjData(m)
qpos, qvel = control.reference_qpos_qvel(pool, np.arange(len(pool.hinge)), m.actuator_ctrlrange[:, 0] - 10, m.actuator_ctrlrange[:, 1] + 10)
foot = [g for g in range(m.ngeom) if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) in ("L_Ankle", "R_Ankle", "L_Toe", "R_Toe")]
low = []
for f in range(len(qpos)):
    d.qpos[:] = qpos[f]; mujoco.mj_kinematics(m, d)
    lows = []
    for g in foot:
        c = d.geom_xpos[g]; R = d.geom_xmat[g].reshape(3, 3); s = m.geom_size[g]
        lows.append(min((c + R @ (np.array([a, b, e]) * s))[2] for a in (-1, 1) for b in (-1, 1) for e in (-1, 1)))
    low.append(min(lows))
low = np.array(low)
print("lowest foot point per frame: p5/p50/p95/max", np.percentile(low, [5, 50, 95]).round(3), low.max().round(3), "frames > 1.5 cm", (low > 0.015).mean().round(3), "< -1 cm (penetrating)", (low < -0.01).mean().round(3))
print(low[:60].round(3))
