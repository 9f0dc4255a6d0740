"""Probe: which bodies end a policy's episodes on its own training pool (session 7).

The periodic check's rollouts (32 fixed starts, 150 steps, deterministic, unassisted) with the
tracked-joint stop moved out of the way: for each start it records the first step a masked body
is past ``THRESHOLD`` m from the reference (the check's stop; which body, and the mask kind), and
the fall step. Prints counts by body and the mean steps.

    python training/probes/stop_bodies.py CONFIG POLICY [THRESHOLD]
"""

import collections
import dataclasses
import sys

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.policy import Policy
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.runner import eval_starts


def main():
    cfg = load_config(sys.argv[1], ["env.threads=1"])
    policy = Policy(sys.argv[2])
    threshold = float(sys.argv[3]) if len(sys.argv) > 3 else cfg.env.termination.max_joint_error
    steps, count = cfg.eval_steps, cfg.eval_envs
    env_cfg = dataclasses.replace(override(cfg.env, "num_envs", count), **policy.env_overrides())
    env_cfg = dataclasses.replace(env_cfg, termination=dataclasses.replace(env_cfg.termination, max_joint_error=10.0))
    env = PedestrianEnv(env_cfg)
    env.assist_scale = 0.0
    obs = env.reset(frames=eval_starts(env.pool, count, steps))
    first = np.full(count, -1)
    who, kind = [""] * count, [""] * count
    fall = np.full(count, -1)
    alive = np.ones(count, dtype=bool)
    for k in range(steps):
        mask = env._effective_mask()
        r = env.step(policy(obs))
        pos, _ = env.body_poses()
        ref = env.pool.state(env.frame).pos
        err = np.where(mask, np.linalg.norm(pos - ref, axis=-1), 0.0)
        for i in np.flatnonzero(alive & (first < 0) & (err.max(axis=1) > threshold)):
            first[i], who[i] = k + 1, cv.BODY_NAMES[int(err[i].argmax())]
            kind[i] = "whole" if mask[i].all() else f"{int(mask[i].sum())} bodies"
        ended = alive & (r.terminated | r.truncated)
        fall[ended] = k + 1
        alive &= ~ended
        obs = r.obs
    stopped = first[first > 0]
    print(f"{count} starts, {steps} steps; past {threshold} m: {len(stopped)} (mean step {stopped.mean():.1f}); "
          f"falls or other ends: {(fall > 0).sum()}; check-like survival "
          f"{np.where(first > 0, first, np.where(fall > 0, fall, steps)).mean():.1f}")  # fmt: skip
    ends = np.where(first > 0, first, np.where(fall > 0, fall, steps))
    print("steps survived, sorted:", np.sort(ends).tolist())
    print("first body past the threshold:", collections.Counter(w for w in who if w).most_common())
    print("mask when it happened:", collections.Counter(k for k in kind if k).most_common(6))


if __name__ == "__main__":
    main()
