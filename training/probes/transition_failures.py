"""Probe: do a policy's failures follow the planner's clip transitions? (session 7)

Re-plans a run's pool exactly as ``build_pool`` does (same seed, same draws) to recover each
frame's time since the last motion-matching transition (``Playback.since``), then runs
deterministic, unassisted rollouts from spread starts (falls, tracking and trajectory stops as
configured) and compares the time since the last transition at each failure with its
distribution over all frames the rollouts visited. Also prints transitions per second.

    python training/probes/transition_failures.py CONFIG POLICY [ROLLOUTS] [STEPS]
"""

import dataclasses
import sys

import numpy as np

from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.planner import plan
from pacer_plus_core.policy import Policy
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.trajectory import sample_trajectory_on


def replan(cfg):
    """The pool's plans, as ``references.build_pool`` draws them."""
    e = cfg.env
    terrain = make_terrain(e.terrain, seed=e.terrain_seed, size=e.terrain_size)
    rng = np.random.default_rng(e.seed)
    gestures = [g for g in gesture_clips().values() if g.name != "stand_idle"]
    sampler = dataclasses.replace(e.sampler, duration=e.pool_seconds)
    out = []
    for _ in range(e.pool_plans):
        traj = sample_trajectory_on(rng, terrain, sampler)
        content = gestures[rng.integers(len(gestures))] if rng.random() < e.pool_content_prob else None
        t0 = float(traj.times[0])
        c_start = t0 + rng.uniform(0.5, max(e.pool_seconds - 5.0, 1.0))
        out.append(plan(traj, content=content, content_start=c_start, height_fn=terrain, duration=e.pool_seconds))
    return terrain, out


def main():
    cfg = load_config(sys.argv[1], ["env.threads=1"])
    policy = Policy(sys.argv[2])
    rollouts = int(sys.argv[3]) if len(sys.argv) > 3 else 64
    steps = int(sys.argv[4]) if len(sys.argv) > 4 else 150
    terrain, results = replan(cfg)
    since = np.concatenate([r.playback.since for r in results])
    jumps = sum(int((np.diff(r.playback.offset_id) > 0).sum()) for r in results)
    seconds = sum(r.reference.num_frames for r in results) / 30.0
    print(f"{len(results)} plans, {jumps / seconds:.2f} transitions per second")
    env_cfg = dataclasses.replace(override(cfg.env, "num_envs", rollouts), **policy.env_overrides())
    env = PedestrianEnv(env_cfg, pool=pool_from_plans(results), terrain=terrain)
    pool = env.pool
    assert len(since) == len(pool.hinge), "re-planned pool does not match"
    env.assist_scale = 0.0
    rng = np.random.default_rng(1)
    plans = rng.integers(len(results), size=rollouts)
    room = pool.starts[plans + 1] - pool.starts[plans] - steps - 3
    obs = env.reset(frames=(pool.starts[plans] + rng.random(rollouts) * room).astype(np.int64))
    alive = np.ones(rollouts, dtype=bool)
    visited, failed = [], []
    for _ in range(steps):
        frame = env.frame.copy()
        r = env.step(policy(obs))
        visited.append(since[frame[alive] + 1])
        ended = alive & r.terminated
        failed.extend(since[frame[ended] + 1].tolist())
        alive &= ~(r.terminated | r.truncated)
        obs = r.obs
    visited = np.concatenate(visited)
    failed = np.array(failed)
    bins = [0, 0.2, 0.4, 0.7, 1.0, 2.0, 100]
    hv = np.histogram(visited, bins)[0] / len(visited)
    hf = np.histogram(failed, bins)[0] / max(len(failed), 1)
    print(f"{len(failed)} failures of {rollouts} rollouts; time since the last transition (s):")
    for a, b, v, f in zip(bins[:-1], bins[1:], hv, hf, strict=True):
        print(f"  {a:4.1f}-{b:<5.1f} frames visited {v * 100:5.1f} %   failures {f * 100:5.1f} %")


if __name__ == "__main__":
    main()
