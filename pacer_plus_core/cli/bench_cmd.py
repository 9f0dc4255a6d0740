"""``pacer-plus bench``: throughput benchmarks of the project's parts."""

from __future__ import annotations

import argparse
import json
import time


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench env``."""
    p = sub.add_parser("bench", help="throughput benchmarks")
    bsub = p.add_subparsers(dest="bench_command", required=True, metavar="TARGET")
    env = bsub.add_parser("env", help="environment control steps per second (no policy)")
    env.add_argument("--envs", type=int, default=64, help="parallel pedestrians (default 64)")
    env.add_argument("--seconds", type=float, default=10.0, help="wall seconds to run (default 10)")
    env.add_argument("--terrain", default="mixed", help="terrain family (default mixed)")
    env.add_argument("--actions", choices=["zero", "random"], default="zero",
                     help="residual actions: zero (track the reference) or uniform random")  # fmt: skip
    env.add_argument("--json", action="store_true", help="print JSON")
    env.set_defaults(run=_env)


def _env(args: argparse.Namespace) -> int:
    import numpy as np

    from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv

    if args.envs < 1 or not (args.seconds > 0):
        raise ValueError("--envs must be >= 1 and --seconds > 0")
    t0 = time.perf_counter()
    env = PedestrianEnv(EnvConfig(num_envs=args.envs, terrain=args.terrain, pool_plans=8))
    env.reset()
    setup = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    for k in env.timing:
        env.timing[k] = 0.0
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        a = np.zeros((args.envs, 69)) if args.actions == "zero" else rng.uniform(-1, 1, (args.envs, 69))
        env.step(a)
        steps += 1
    wall = time.perf_counter() - start
    total = steps * args.envs
    report = {
        "envs": args.envs, "seconds": round(wall, 3), "control_steps": total,
        "control_steps_per_s": round(total / wall, 1), "setup_s": round(setup, 2),
        "us_per_env_step": {k: round(1e6 * v / total, 1) for k, v in env.timing.items()},
        "physics_hz": round(1.0 / env.model.opt.timestep), "obs_dim": int(env.reset().shape[1]),
    }  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{report['control_steps_per_s']} control steps/s with {args.envs} envs; "
              f"split (us per env-step): {report['us_per_env_step']}")  # fmt: skip
    return 0
