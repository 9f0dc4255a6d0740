"""Can PPO learn to stand? The learning check on a standing reference (the idle pose held for 15 s).

At 60 Hz physics the PD alone does not hold a standing pose (falls in ~2.4 s); from 90 Hz it does.
    .venv/bin/python training/probes/stand_learning.py SUBSTEPS ITERATIONS [key=value ...]
"""
import sys
import tempfile
import types
from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.humanoid.mjcf import PhysicsConfig
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.learning_check import EASY, WHOLE_BODY
from pacer_plus_core.training.runner import Trainer

# the rate under study, with MuJoCo's default contacts as in session 5
PHYSICS = [f"env.physics.{k}={v}" for k, v in vars(PhysicsConfig.legacy(cv.CONTROL_HZ * int(sys.argv[1]))).items()]

T = 450
g = gesture_clips()["stand_idle"]
idle = mc.MotionClip("idle", 30.0, np.repeat(g.root_pos[:1], T, 0), np.repeat(g.local_rot[:1], T, 0))
idle = mc.MotionClip("idle", 30.0, idle.root_pos - [0, 0, mc.soles(idle)[..., 2].min()], idle.local_rot)
xy = idle.root_pos[0, :2]
fake = types.SimpleNamespace(reference=idle, times=np.arange(T) / 30.0, content_mask=np.zeros((T, 24), bool),
                             trajectory=types.SimpleNamespace(position=lambda t: np.broadcast_to(xy, np.shape(t) + (2,)).copy()))
terrain = make_terrain("flat")
cfg = override(load_config("cpu", EASY + PHYSICS + ["env.assist=0", "threads=1", "env.threads=1"] + sys.argv[3:]), "env.masks", WHOLE_BODY)
env = PedestrianEnv(cfg.env, pool=pool_from_plans([fake]), terrain=terrain)
starts = np.linspace(0, T - 153, 32).astype(np.int64)
with tempfile.TemporaryDirectory() as tmp:
    tr = Trainer(cfg, Path(tmp), env=env)
    print(0, tr.evaluate(150, starts, 0.0), flush=True)
    for it in range(1, int(sys.argv[2]) + 1):
        tr.iterate()
        if it % 50 == 0:
            print(it, tr.evaluate(150, starts, 0.0), flush=True)
