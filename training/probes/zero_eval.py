import sys, numpy as np
from pacer_plus_core import evaluation as ev
class Zero:
    def __init__(self, assist): self.assist = assist
    def env_overrides(self): return {"with_prior": True, "residual_actions": True, "action_scale": 0.5, "feedforward": True, "assist": self.assist}
    def __call__(self, obs): return np.zeros((len(obs), 69))
p = Zero(float(sys.argv[1]))
for c in ev.load_suite("standard"):
    r = ev.run_case(c, p)
    top = sorted(r["joint_error_mm"].items(), key=lambda kv: -kv[1])[:2]
    print(c.name, r["success"], r["frames"], r["ended_by"], round(r["traj_error_m"], 3), r["mpjpe_mm"]["whole"] and round(r["mpjpe_mm"]["whole"]), r["assist_force_n"], top, flush=True)
