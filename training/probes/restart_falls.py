"""Probe: are a policy's falls on the standard suite events in the reference or drift since the start?

Each standard case is run falls-only (tracking and trajectory bounds off) from several start
frames of the same planned reference (reference-state initialisation there). If the falls come at
the same reference frame whatever the start, a stretch of the reference is what the policy cannot
do; if they come a similar time after each start, it is drift the policy does not correct.

    python training/probes/restart_falls.py POLICY [START_FRAME ...]   (default 0 90 180 270)
"""

import dataclasses
import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.planner import plan
from pacer_plus_core.policy import Policy
from pacer_plus_core.terrain import make_terrain


def falls(case, policy, starts):
    """Fall frame (reference frame index) for each start, None where it stays up to the end."""
    terrain = make_terrain(case.terrain, seed=case.terrain_seed)
    traj = ev._trajectory(case, terrain)
    clip, default_part = ev._content(case)
    part = default_part or (case.part if case.part != "confidence" else "whole")
    result = plan(traj, content=clip, part=part, content_start=float(traj.times[0]) + case.start,
                  height_fn=terrain, duration=case.duration)  # fmt: skip
    frames = result.reference.num_frames
    cfg = EnvConfig(num_envs=1, masks=MaskSampler(probs=(("none", 1.0),), switch_range=(1e6, 1e6 + 1)),
                    **policy.env_overrides())  # fmt: skip
    term = dataclasses.replace(cfg.termination, max_joint_error=10.0, max_traj_error=10.0, episode_steps=10**6)
    env = PedestrianEnv(dataclasses.replace(cfg, termination=term), pool=pool_from_plans([result]), terrain=terrain)
    mask = ev._mask(case)
    out = []
    for start in starts:
        env.mask[:] = mask
        obs = env.reset(frames=np.array([start]))
        env.mask[:] = mask
        fall = None
        for k in range(frames - 2 - start):
            r = env.step(policy(obs))
            if r.reason[0] != 0:
                fall = start + k + 1
                break
            obs = r.obs
        out.append(fall)
    return out


def main():
    policy = Policy(sys.argv[1])
    starts = [int(s) for s in sys.argv[2:]] or [0, 90, 180, 270]
    print("case                 " + "  ".join(f"start {s:3d}" for s in starts) + "   (fall frame; '-' = up to the end)")
    for case in ev.load_suite("standard"):
        got = falls(case, policy, starts)
        cells = "  ".join(f"{'-' if g is None else g:>9}" for g in got)
        print(f"{case.name:20s} {cells}", flush=True)


if __name__ == "__main__":
    main()
