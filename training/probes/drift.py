import numpy as np
from pacer_plus_core import rotations as rot, conventions as cv
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.trajectory import Trajectory
cfg = override(load_config("cpu", EASY + ["env.assist=0", "env.threads=1", "env.termination.fall_height=-1", "env.termination.min_pelvis_height=-1", "env.termination.max_traj_error=100"]), "env.masks", WHOLE_BODY)
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
starts = np.linspace(0, len(env.pool.hinge) - 93, 32).astype(np.int64)
env.reset(frames=starts)
print("step  dz_pelvis  d_fwd  pitch_err(deg,+fwd)  roll_err  d_vfwd  CoM-fwd-vs-ref")
for t in range(36):
    env.step(np.zeros((32, 69)))
    pos, q = env.body_poses()
    ref = env.pool.state(env.frame)
    yaw = rot.heading_angle(ref.rot[:, 0]); c, s = np.cos(yaw), np.sin(yaw)
    d = pos[:, 0] - ref.pos[:, 0]
    fwd = c * d[:, 0] + s * d[:, 1]
    e = rot.quat_to_axis_angle(rot.quat_mul(q[:, 0], rot.quat_conjugate(ref.rot[:, 0])))
    pitch = -s * e[:, 0] + c * e[:, 1]; roll = c * e[:, 0] + s * e[:, 1]
    if t % 3 == 2:
        print(t + 1, round(float(d[:, 2].mean()), 3), round(float(fwd.mean()), 3), round(float(np.degrees(pitch).mean()), 1), round(float(np.degrees(roll).mean()), 1))
