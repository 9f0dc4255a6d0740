"""Virtual model control: the assist's pelvis wrench realised by stance-leg joint torques (tau = -J_foot^T W)."""
import sys, json, numpy as np, mujoco
from pacer_plus_core import conventions as cv, rotations as rot
from pacer_plus_core.env import control
from pacer_plus_core.env.pedestrian_env import EnvConfig
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.env.rewards import FALL_BODIES
from pacer_plus_core.humanoid.body import design_body, BodyParams
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory

g = dict(kp=2000.0, kd=300.0, kpr=600.0, kdr=60.0, fmax=700.0, tmax=300.0, scale=1.0, legs_only=1)
g.update(json.loads(sys.argv[1]) if len(sys.argv) > 1 else {})
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
pool = pool_from_plans([walk])
m = scene_model(design_body(BodyParams()), terrain)
lo, hi = m.actuator_ctrlrange[:, 0].copy(), m.actuator_ctrlrange[:, 1].copy()
ratio = control.kd_over_kp(m)
B = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in cv.BODY_NAMES}
def dofs(names): return np.concatenate([np.arange(m.body_dofadr[B[n]], m.body_dofadr[B[n]] + m.body_dofnum[B[n]]) for n in names])
LEG = {"L": dofs(["L_Hip", "L_Knee", "L_Ankle"]), "R": dofs(["R_Hip", "R_Knee", "R_Ankle"])}
FOOT_GEOMS = {k: {gi for gi in range(m.ngeom) if m.geom_bodyid[gi] in (B[f"{k}_Ankle"], B[f"{k}_Toe"])} for k in "LR"}
jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))

def vmc(d, f):
    s = g["scale"]
    pos, vel = d.xpos[1], d.qvel[:3]
    quat = d.xquat[1]
    w = rot.quat_apply(quat[None], d.qvel[None, 3:6])[0]
    F = s * (g["kp"] * (pool.body.pos[f, 0] - pos) + g["kd"] * (pool.body.vel[f, 0] - vel))
    err = rot.quat_to_axis_angle(rot.quat_mul(pool.body.rot[f, 0][None], rot.quat_conjugate(quat[None])))[0]
    T = s * (g["kpr"] * err + g["kdr"] * (pool.body.angvel[f, 0] - w))
    F *= min(1.0, s * g["fmax"] / max(np.linalg.norm(F), 1e-9)); T *= min(1.0, s * g["tmax"] / max(np.linalg.norm(T), 1e-9))
    touching = {k: False for k in "LR"}
    for c in d.contact[: d.ncon]:
        for k in "LR":
            if c.geom1 in FOOT_GEOMS[k] or c.geom2 in FOOT_GEOMS[k]:
                touching[k] = True
    stance = [k for k in "LR" if touching[k]]
    tau = np.zeros(m.nv)
    for k in stance:
        mujoco.mj_jacBody(m, d, jp, jr, B[f"{k}_Ankle"])
        idx = LEG[k]
        tau[idx] -= (jp[:, idx].T @ F + jr[:, idx].T @ T) / len(stance)
    return tau, len(stance)

n_starts, steps = 32, 90
starts = np.linspace(0, len(pool.hinge) - steps - 3, n_starts).astype(np.int64)
surv = []; tau_mean = []
for f0 in starts:
    d = mujoco.MjData(m)
    qpos, qvel = control.reference_qpos_qvel(pool, np.array([f0]), lo, hi)
    d.qpos[:], d.qvel[:] = qpos[0], qvel[0]; mujoco.mj_forward(m, d)
    f = f0; alive = 0
    for t in range(steps):
        f1 = f + 1
        d.ctrl[:] = control.pd_targets(np.zeros((1, 69)), pool.hinge[f1][None], pool.hinge_vel[f1][None], ratio, 0.5, True, True, lo, hi)[0]
        for sub in range(cv.PHYSICS_SUBSTEPS):
            tau, ns = vmc(d, f1) if g["scale"] > 0 else (np.zeros(m.nv), 0)
            d.qfrc_applied[:] = tau
            mujoco.mj_step(m, d)
            tau_mean.append(np.abs(tau).max())
        mujoco.mj_kinematics(m, d)
        f = f1
        h = d.xpos[1:, 2] - terrain.height_at(d.xpos[1:, :2])
        if np.any(h[list(FALL_BODIES)] < 0.12) or h[0] < 0.45 or np.linalg.norm(d.xpos[1, :2] - pool.traj_now[f]) > 0.5:
            break
        alive += 1
    surv.append(alive)
print(json.dumps(g), "survival", np.mean(surv), "min", np.min(surv), "max |tau|", round(float(np.mean(tau_mean)), 1), flush=True)
