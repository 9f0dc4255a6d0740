"""CMA-ES over the SIMBICON-style feedback gains, objective: mean survival on the learning-check walk."""
import sys, json, time, numpy as np, cma
sys.path.insert(0, __import__("os").path.dirname(__file__))
import simbicon as sb
from pacer_plus_core import conventions as cv
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.trajectory import Trajectory

KEYS = ["stance_speed", "cd", "cv", "sw", "sw_lat", "world", "torso", "ank", "ank_lat"]
n, steps = 24, 120
cfg = override(load_config("cpu", EASY + ["env.assist=0", f"env.num_envs={n}", "env.threads=1"]), "env.masks", WHOLE_BODY)
terrain = make_terrain("flat")
walk = plan(Trajectory.from_waypoints(np.array([[-8.0, 0.0], [8.0, 0.0]]), speed=1.2), height_fn=terrain)
env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
starts = np.linspace(0, len(env.pool.hinge) - steps - 5, n).astype(np.int64)

def survival(x):
    g = dict(zip(KEYS, x)); g["stance_speed"] = abs(g["stance_speed"])
    env.reset(frames=starts)
    prev = env._xpos[:, 1:].copy() - env.pool.state(env.frame).vel * cv.CONTROL_DT
    alive = np.ones(n, bool); surv = np.zeros(n)
    for t in range(steps):
        a = sb.feedback(env, g, prev)
        prev = env._xpos[:, 1:].copy()
        r = env.step(a)
        alive &= ~(r.terminated | r.truncated); surv += alive
        if not alive.any(): break
    return float(surv.mean())

x0 = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
print("zero feedback", survival(x0), flush=True)
es = cma.CMAEvolutionStrategy(x0, 0.5, {"popsize": 10, "seed": int(sys.argv[1]) if len(sys.argv) > 1 else 1, "verbose": -9})
t0 = time.time(); best = (0, None)
for gen in range(int(sys.argv[2]) if len(sys.argv) > 2 else 40):
    xs = es.ask(); fs = [survival(x) for x in xs]
    es.tell(xs, [-f for f in fs])
    i = int(np.argmax(fs))
    if fs[i] > best[0]: best = (fs[i], list(map(float, xs[i])))
    print(gen, round(time.time() - t0), "gen best", round(fs[i], 1), "mean", round(np.mean(fs), 1), "best", round(best[0], 1), flush=True)
print(json.dumps({"best": best[0], "gains": dict(zip(KEYS, best[1]))}))
