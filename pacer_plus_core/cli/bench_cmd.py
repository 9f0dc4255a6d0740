"""``pacer-plus bench``: throughput benchmarks of the project's parts."""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path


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
    rt = bsub.add_parser("runtime", help="realtime factor of physics pedestrians (planner + policy + MuJoCo + bag)")
    rt.add_argument("--pedestrians", default="1,10,50,100", help="comma-separated counts (default 1,10,50,100)")
    rt.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per count (default 5)")
    rt.add_argument("--policy", type=Path, help="policy file (default: the newest in training/runs, else random)")
    rt.add_argument("--json", action="store_true", help="print JSON")
    rt.set_defaults(run=_runtime)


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


def _default_policy():
    import numpy as np

    from pacer_plus_core.policy import Policy

    files = sorted(Path("training/runs").glob("*/policy.safetensors"), key=lambda f: f.stat().st_mtime)
    if files:
        return Policy(files[-1]), str(files[-1])
    return (lambda obs: np.zeros((len(obs), 69))), "zero residual (no policy file found)"


def _runtime(args: argparse.Namespace) -> int:
    import numpy as np

    from pacer_plus_core import conventions as cv
    from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
    from pacer_plus_core.env.references import pool_from_plans
    from pacer_plus_core.planner import plan
    from pacer_plus_core.recording import BagRecorder
    from pacer_plus_core.terrain import make_terrain
    from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory

    counts = [int(c) for c in args.pedestrians.split(",") if c.strip()]
    if not counts or min(counts) < 1:
        raise ValueError("--pedestrians must list positive counts")
    if args.policy:
        from pacer_plus_core.policy import Policy

        policy, name = Policy(args.policy), str(args.policy)
    else:
        policy, name = _default_policy()
    terrain = make_terrain("curb", seed=0)
    rng = np.random.default_rng(0)
    results = []
    for n in counts:
        t0 = time.perf_counter()
        plans = [plan(sample_trajectory(rng, SamplerConfig(duration=args.seconds + 2.0),
                                        start=tuple(terrain.sample_walkable(rng, 1)[0])),
                      height_fn=terrain, duration=args.seconds + 2.0) for _ in range(n)]  # fmt: skip
        t_plan = time.perf_counter() - t0
        env = PedestrianEnv(EnvConfig(num_envs=n), pool=pool_from_plans(plans), terrain=terrain)
        obs = env.reset(frames=env.pool.starts[:-1])
        for k in env.timing:
            env.timing[k] = 0.0
        tmp = Path(tempfile.mkdtemp(prefix="pacer_bench_"))
        rec = BagRecorder(tmp / "bag")
        steps = round(args.seconds * cv.CONTROL_HZ)
        t_inf = t_io = 0.0
        falls = 0
        start = time.perf_counter()
        for k in range(steps):
            a = time.perf_counter()
            act = policy(obs)
            b = time.perf_counter()
            r = env.step(act)
            c = time.perf_counter()
            falls += int(np.sum(r.terminated))
            states = {str(i): (env._xpos[i, 1:], env._xquat[i, 1:], env._qpos[i, 7:], env._qvel[i, 6:])
                      for i in range(n)}  # fmt: skip
            rec.write_frame(k / cv.CONTROL_HZ, states)
            t_io += time.perf_counter() - c
            t_inf += b - a
            obs = r.obs
        wall = time.perf_counter() - start
        rec.close()
        shutil.rmtree(tmp, ignore_errors=True)
        results.append({
            "pedestrians": n, "realtime_factor": round(args.seconds / (wall + t_plan), 3),
            "realtime_factor_without_planning": round(args.seconds / wall, 3), "falls": falls,
            "seconds": {"planner": round(t_plan, 3), "physics": round(env.timing["physics"], 3),
                        "observations": round(env.timing["observations"] + env.timing["rewards"], 3),
                        "resets": round(env.timing["resets"], 3), "inference": round(t_inf, 3),
                        "io": round(t_io, 3)},
        })  # fmt: skip
    report = {"results": results, "sim_seconds": args.seconds, "policy": name}
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for r in results:
            print(f"{r['pedestrians']:4d} pedestrians: realtime x{r['realtime_factor']}  {r['seconds']}")
    return 0
