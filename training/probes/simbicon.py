"""Zero-policy survival with SIMBICON-style balance feedback expressed as residual actions."""
import sys, json, numpy as np
from pacer_plus_core import conventions as cv, rotations as rot
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.trajectory import Trajectory

def H(body, ax): return 3 * (cv.BODY_INDEX[body] - 1) + "xyz".index(ax)
B = cv.BODY_INDEX
LEGS = {"L": ("L_Hip", "L_Ankle"), "R": ("R_Hip", "R_Ankle")}

def feedback(env, g, prev_pos):
    n = env.num_envs
    pos = env._xpos[:, 1:]
    ref = env.pool.state(env.frame)
    vel = (pos - prev_pos) / cv.CONTROL_DT
    yaw = rot.heading_angle(env._xquat[:, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    def toh(v):  # world xy -> heading frame (forward, left)
        return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]], -1)
    # pelvis attitude error in the heading frame (roll, pitch)
    e_w = rot.quat_to_axis_angle(rot.quat_mul(env._xquat[:, 1], rot.quat_conjugate(ref.rot[:, 0])))
    e_h = np.stack([c * e_w[:, 0] + s * e_w[:, 1], -s * e_w[:, 0] + c * e_w[:, 1]], -1)  # roll(x), pitch(y)
    act = np.zeros((n, 69))
    ank_speed = {k: np.linalg.norm(ref.vel[:, B[a], :2], axis=-1) for k, (_, a) in LEGS.items()}
    stance = {k: ank_speed[k] < g["stance_speed"] for k in LEGS}
    for k, (hip, ank) in LEGS.items():
        other = "R" if k == "L" else "L"
        swing = ~stance[k] & stance[other]
        st = stance[k]
        a_other = LEGS[other][1]
        d_sim = toh(pos[:, 0, :2] - pos[:, B[a_other], :2])
        d_ref = toh(ref.pos[:, 0, :2] - ref.pos[:, B[a_other], :2])
        v_err = toh(vel[:, 0, :2] - ref.vel[:, 0, :2])
        e = g["cd"] * (d_sim - d_ref) + g["cv"] * v_err  # (n, 2): forward, left
        # swing hip: place the foot (hip_y negative = forward; hip_x positive = left)
        act[:, H(hip, "y")] += np.where(swing, -g["sw"] * e[:, 0] - g["world"] * e_h[:, 1], 0.0)
        act[:, H(hip, "x")] += np.where(swing, g["sw_lat"] * e[:, 1] - g["world"] * e_h[:, 0], 0.0)
        # stance hip: stiffer pelvis attitude
        act[:, H(hip, "y")] += np.where(st, g["torso"] * e_h[:, 1], 0.0)
        act[:, H(hip, "x")] += np.where(st, g["torso"] * e_h[:, 0], 0.0)
        # stance ankle
        d_own = toh(pos[:, 0, :2] - pos[:, B[ank], :2]) - toh(ref.pos[:, 0, :2] - ref.pos[:, B[ank], :2])
        e_a = g["cd"] * d_own + g["cv"] * v_err
        act[:, H(ank, "y")] += np.where(st, g["ank"] * e_a[:, 0], 0.0)
        act[:, H(ank, "x")] += np.where(st, g["ank_lat"] * e_a[:, 1], 0.0)
    return np.clip(act / env.config.action_scale, -1, 1)

def run(g, n=32, steps=150, terrain_kind="flat", seed=0):
    cfg = override(load_config("cpu", EASY + ["env.assist=0", f"env.num_envs={n}"]), "env.masks", WHOLE_BODY)
    terrain = make_terrain(terrain_kind)
    walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
    env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
    starts = np.linspace(0, len(env.pool.hinge) - steps - 5, n).astype(np.int64)
    env.reset(frames=starts)
    prev = env._xpos[:, 1:].copy() - env.pool.state(env.frame).vel * cv.CONTROL_DT
    alive = np.ones(n, bool); surv = np.zeros(n)
    for t in range(steps):
        a = feedback(env, g, prev) if g else np.zeros((n, 69))
        prev = env._xpos[:, 1:].copy()
        r = env.step(a)
        alive &= ~(r.terminated | r.truncated); surv += alive
    return float(surv.mean())

BASE = dict(stance_speed=0.5, cd=0.5, cv=0.3, sw=1.0, sw_lat=1.0, world=1.0, torso=1.0, ank=0.0, ank_lat=0.0)
if __name__ == "__main__":
    g = dict(BASE); g.update(json.loads(sys.argv[1]) if len(sys.argv) > 1 else {})
    print(json.dumps(g), "survival", round(run(g), 1), flush=True)
