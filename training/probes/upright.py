"""How long does a checkpoint stay upright at assist 0 on the learning-check walk, and how far behind does it get?"""
import sys, tempfile, numpy as np, torch
from pathlib import Path
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import WHOLE_BODY
from pacer_plus_core.training.runner import Trainer
from pacer_plus_core.training import checkpoint
from pacer_plus_core.trajectory import Trajectory
run = Path(sys.argv[1]); assist = float(sys.argv[2]); steps = int(sys.argv[3]) if len(sys.argv) > 3 else 150
cfg = load_config("cpu", ["env.num_envs=32", "env.terrain=flat", "env.termination.max_joint_error=10",
                          "env.termination.max_traj_error=10", "env.termination.episode_steps=1000", "threads=1", "env.threads=1"])
cfg = override(cfg, "env.masks", WHOLE_BODY)
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-10.0, 0.0], [10.0, 0.0]]), speed=1.2), height_fn=terrain)
env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
t = Trainer(cfg, Path(tempfile.mkdtemp()), env=env)
if run.name != "zero":
    checkpoint.load(run, t._modules())
env.assist_scale = assist
starts = np.linspace(0, 200, 32).astype(np.int64)
obs = env.reset(frames=starts)
alive = np.ones(32, bool); surv = np.zeros(32); lag = []
for k in range(steps):
    if run.name == "zero":
        act = np.zeros((32, 69))
    else:
        with torch.no_grad():
            act = t.model.act(torch.from_numpy(obs), deterministic=True).numpy()
    r = env.step(act)
    alive &= r.reason == 0
    surv += alive
    pos, _ = env.body_poses()
    ref = env.pool.state(env.frame).pos
    lag.append(np.where(alive, np.linalg.norm(pos[:, 0, :2] - ref[:, 0, :2], axis=1), np.nan))
    obs = r.obs
lag = np.array(lag)
print(run.name, "assist", assist, "upright steps", surv.mean(), "min", surv.min(), "reasons", np.bincount(r.reason, minlength=5),
      "root lag at 30/60/120 steps", [round(float(np.nanmean(lag[i])), 3) if np.isfinite(lag[i]).any() else None for i in (29, 59, 119)])
