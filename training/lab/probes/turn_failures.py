"""Probe: do a policy's tracking stops come at the reference's turns?

Runs the policy (mean actions) from random starts in the pool of a training config and, for every
episode that ends by the tracked-joint stop, takes how fast the reference path turned over the
second before the end; prints its distribution beside the same for all frames visited, and the
stops per 1,000 steps by reference speed.

    python training/lab/probes/turn_failures.py CONFIG POLICY [STEPS]
"""

import collections
import sys

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.rewards import Termination
from pacer_plus_core.policy import Policy
from pacer_plus_core.training.config import load_config, override


def turn_rate(pool, window: int) -> np.ndarray:
    """The reference path's heading change over the ``window`` frames before each pool frame, per
    second (rad/s; from the trajectory target, so the pelvis' sway within a step does not count)."""
    d = np.gradient(pool.traj_now, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    out = np.zeros(len(heading))
    for a, b in zip(pool.starts[:-1], pool.starts[1:], strict=True):
        h = np.unwrap(heading[a:b])
        moving = np.linalg.norm(d[a:b], axis=1) > 1e-4
        h = np.where(moving, h, np.nan)
        turn = np.abs(h[window:] - h[:-window]) / (window * cv.CONTROL_DT)
        out[a + window:b] = np.nan_to_num(turn)
    return out


def main():
    cfg = load_config(sys.argv[1])
    policy = Policy(sys.argv[2])
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 600
    env_cfg = override(override(cfg.env, "num_envs", 64), "threads", 1)
    env = PedestrianEnv(env_cfg)
    window = int(1.0 / cv.CONTROL_DT)
    rate = turn_rate(env.pool, window)
    obs = env.reset()
    speed = np.linalg.norm(env.pool.root_vel[:, :2], axis=1)
    at_stop, visited, reasons = [], [], collections.Counter()
    speed_stop, speed_visited = [], []
    for _ in range(steps):
        before = env.frame.copy()
        r = env.step(policy(obs))
        visited.append(rate[before])
        speed_visited.append(speed[before])
        for i in np.flatnonzero(r.reason):
            kind = Termination(int(r.reason[i])).name.lower()
            reasons[kind] += 1
            if kind == "tracking":
                f = int(before[i])
                at_stop.append(rate[f])
                speed_stop.append(speed[max(f - window, 0):f + 1].mean())
        obs = r.obs
    visited = np.concatenate(visited)
    at_stop = np.array(at_stop)
    q = [50, 75, 90]
    print("ends:", dict(reasons))
    print("turn rate (rad/s) percentiles 50/75/90, path's turn over the second before a tracking stop:",
          np.round(np.percentile(at_stop, q), 2) if len(at_stop) else "-")
    print("turn rate (rad/s) percentiles 50/75/90, the second before any frame visited:", np.round(np.percentile(visited, q), 2))
    print("share of visited frames turning > 1 rad/s:", round(float((visited > 1).mean()), 3),
          "; of tracking stops:", round(float((at_stop > 1).mean()), 3) if len(at_stop) else "-")
    bins = [0.0, 0.4, 0.8, 1.2, 1.6, 9.0]
    hv = np.histogram(np.concatenate(speed_visited), bins)[0]
    hs = np.histogram(np.array(speed_stop), bins)[0]
    print("reference speed (m/s) bin: tracking stops per 1,000 steps visited:",
          {f"{a:.1f}-{b:.1f}": round(float(1000 * s_ / max(v, 1)), 1)
           for a, b, s_, v in zip(bins[:-1], bins[1:], hs, hv, strict=True)})


if __name__ == "__main__":
    main()
