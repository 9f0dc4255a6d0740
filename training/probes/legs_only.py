"""Learning check with the policy acting on legs and trunk only (arms, neck and head follow the reference)."""
import json, sys, numpy as np
from pacer_plus_core import conventions as cv
import pacer_plus_core.env.pedestrian_env as pe
from pacer_plus_core.training.learning_check import learning_check
FREE = [n for n in cv.BODY_NAMES[1:] if any(k in n for k in ("Thorax", "Shoulder", "Elbow", "Wrist", "Hand", "Neck", "Head"))]
idx = np.concatenate([np.arange(3 * (cv.BODY_INDEX[n] - 1), 3 * cv.BODY_INDEX[n]) for n in FREE])
orig = pe.PedestrianEnv.step
def step(self, actions):
    a = np.array(actions, dtype=np.float64, copy=True); a[:, idx] = 0.0
    return orig(self, a)
pe.PedestrianEnv.step = step
print(len(idx), "action dims fixed to the reference:", FREE, flush=True)
print(json.dumps(learning_check(300, ["env.assist=0", "threads=1", "env.threads=1"], 100, log=lambda s: print(s, flush=True))))
