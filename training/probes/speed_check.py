"""The learning check on a straight walk at another speed (the check's own walk is 1.2 m/s).

    .venv/bin/python training/probes/speed_check.py SPEED ITERATIONS [key=value ...]
"""
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.training.runner import Trainer
from pacer_plus_core.trajectory import Trajectory

speed, iterations = float(sys.argv[1]), int(sys.argv[2])
cfg = override(load_config("cpu", EASY + ["env.assist=0", "threads=1", "env.threads=1"] + sys.argv[3:]),
               "env.masks", WHOLE_BODY)
terrain = make_terrain("flat")
half = max(6.0, 5.0 * speed)
walk = plan(Trajectory.from_waypoints(np.array([[-half, 0.0], [half, 0.0]]), speed=speed), height_fn=terrain)
env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
starts = np.linspace(0, len(env.pool.hinge) - 93, 32).astype(np.int64)
with tempfile.TemporaryDirectory() as tmp:
    tr = Trainer(cfg, Path(tmp), env=env)
    print(json.dumps({"iteration": 0, **tr.evaluate(90, starts, 0.0)}), flush=True)
    for it in range(1, iterations + 1):
        tr.iterate()
        if it % 50 == 0:
            print(json.dumps({"iteration": it, "samples": tr.progress.samples, **tr.evaluate(90, starts, 0.0)}),
                  flush=True)
