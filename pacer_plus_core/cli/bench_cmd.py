"""``pacer-plus bench``: throughput benchmarks of the project's parts."""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from pacer_plus_core.cli.args import counts, integer, number


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench env``."""
    p = sub.add_parser("bench", help="throughput benchmarks")
    bsub = p.add_subparsers(dest="bench_command", required=True, metavar="TARGET")
    env = bsub.add_parser("env", help="environment control steps per second (no policy)")
    env.add_argument("--envs", type=integer(1, 4096), default=64, help="parallel pedestrians (default 64)")
    env.add_argument("--seconds", type=number(0.0, 3600.0, lo_open=True), default=10.0,
                     help="wall seconds to run (default 10)")
    env.add_argument("--terrain", default="mixed", help="terrain family (default mixed)")
    env.add_argument("--actions", choices=["zero", "random"], default="zero",
                     help="residual actions: zero (track the reference) or uniform random")  # fmt: skip
    env.add_argument("--json", action="store_true", help="print JSON")
    env.set_defaults(run=_env)
    rt = bsub.add_parser("runtime", help="realtime factor of the runtime (policy + MuJoCo + bag), per stage")
    rt.add_argument("--pedestrians", type=counts(1), default="10,50,100",
                    help="comma-separated physics pedestrian counts (default 10,50,100)")  # fmt: skip
    rt.add_argument("--kinematic", type=counts(1), default="1000",
                    help="comma-separated kinematic counts (default 1000)")
    rt.add_argument("--threads", type=integer(1, 64), default=2, help="physics threads (default 2)")
    rt.add_argument("--processes", type=integer(1, 256), default=1,
                    help="split the pedestrians over this many runtime processes (runtime.shards), --threads "
                    "physics threads each (default 1: one process)")  # fmt: skip
    rt.add_argument("--no-record", dest="record", action="store_false", help="do not write a bag")
    rt.add_argument("--seconds", type=number(0.0, 86400.0, lo_open=True), default=5.0,
                    help="simulated seconds per count (default 5)")
    rt.add_argument("--path-seconds", type=number(0.0, 3600.0, lo_open=True),
                    help="each random path lasts this long, and a pedestrian gets a new one from where it is when its "
                    "path ends (default: one path for the whole run); for long runs on a small terrain")  # fmt: skip
    rt.add_argument("--terrain-size", type=number(5.0, 500.0), default=20.0,
                    help="side of the curb terrain (m, default 20); long runs need room for their random paths")
    rt.add_argument("--policy", type=Path,
                    help="policy file (default: the shipped one, else the newest in training/runs)")
    rt.add_argument("--seed", type=integer(0, 2**31 - 1), default=0,
                    help="seed of the random paths (default 0; the physics is deterministic, so only another "
                    "seed gives other walks)")  # fmt: skip
    rt.add_argument("--json", action="store_true", help="print JSON")
    rt.set_defaults(run=_runtime)
    rel = bsub.add_parser("reliability", help="bad input, faults and long runs: fuzzed channels, SIGKILL while "
                          "recording, a full disk, a path flood, add/remove churn, a soak")  # fmt: skip
    rel.add_argument("--inputs", type=integer(0), default=10000, help="generated inputs per channel (default 10000)")
    rel.add_argument("--channels", metavar="NAMES",
                     help="only these input channels, comma-separated (default: every one; names as in the JSON)")
    rel.add_argument("--trials", type=integer(0), default=20, help="SIGKILLs of a recording child (default 20)")
    rel.add_argument("--churn", type=integer(0), default=1000, help="add/remove cycles (default 1000)")
    rel.add_argument("--flood-seconds", type=number(0.0, 3600.0, lo_open=True), default=30.0,
                     help="seconds of a 30 Hz runtime under 1 kHz path requests (default 30)")  # fmt: skip
    rel.add_argument("--soak-minutes", type=number(0.0, 1440.0), default=60.0,
                     help="simulated minutes of the soak (default 60; 0: no soak)")  # fmt: skip
    rel.add_argument("--soak-pedestrians", type=integer(0, 10000), default=50,
                     help="pedestrians in the soak (default 50)")
    rel.add_argument("--soak-mode", choices=["physics", "kinematic"], default="physics",
                     help="physics (the shipped policy) or kinematic pedestrians in the soak (default physics)")
    rel.add_argument("--json", action="store_true", help="print JSON")
    rel.set_defaults(run=_reliability)


def _env(args: argparse.Namespace) -> int:
    import numpy as np

    from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv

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
    from pacer_plus_core.policy import Policy
    from pacer_plus_core.runtime.session import DEFAULT_POLICY

    if DEFAULT_POLICY.is_file():
        return Policy(DEFAULT_POLICY), str(DEFAULT_POLICY)
    files = sorted(Path("training/runs").glob("*/policy.safetensors"), key=lambda f: f.stat().st_mtime)
    if files:
        return Policy(files[-1]), str(files[-1])
    raise ValueError("no policy file: pass --policy")


def _runtime(args: argparse.Namespace) -> int:
    import numpy as np

    from pacer_plus_core import conventions as cv
    from pacer_plus_core.recording import BagRecorder
    from pacer_plus_core.runtime import Simulation
    from pacer_plus_core.runtime.shards import ShardedSimulation
    from pacer_plus_core.terrain import make_terrain
    from pacer_plus_core.trajectory import SamplerConfig, next_path, sample_trajectory_on

    phys_counts, kin_counts = args.pedestrians, args.kinematic  # lists of positive counts (cli.args.counts)
    if args.processes > 1 and args.path_seconds is not None:
        raise ValueError("--path-seconds re-paths pedestrians in the loop, which --processes does not do; drop one")
    if args.policy:
        from pacer_plus_core.policy import Policy

        policy, name = Policy(args.policy), str(args.policy)
    else:
        policy, name = _default_policy()
    terrain = make_terrain("curb", seed=0, size=args.terrain_size)
    results = []
    for mode, n in [("physics", c) for c in phys_counts] + [("kinematic", c) for c in kin_counts]:
        rng = np.random.default_rng(args.seed)
        chosen = policy if mode == "physics" else None
        if args.processes > 1:
            sim = ShardedSimulation(terrain, policy=chosen, processes=args.processes, threads=args.threads)
        else:
            sim = Simulation(terrain, policy=chosen, threads=args.threads)
        t0 = time.perf_counter()
        path_s = args.seconds + 2.0 if args.path_seconds is None else args.path_seconds
        # paths that stay on the terrain: a body beyond its border falls into the void
        trajs = [sample_trajectory_on(rng, terrain, SamplerConfig(duration=path_s)) for _ in range(n)]
        t_paths = time.perf_counter() - t0  # the bench's own input (~20 ms a path), not the product's planning
        t0 = time.perf_counter()
        sim.add_many([{"pid": str(i), "trajectory": traj, "mode": mode} for i, traj in enumerate(trajs)])
        ends = {str(i): float(traj.times[-1]) for i, traj in enumerate(trajs)}
        t_plan = time.perf_counter() - t0
        tmp = Path(tempfile.mkdtemp(prefix="pacer_bench_"))
        rec = BagRecorder(tmp / "bag") if args.record else None
        t_io = 0.0
        start = time.perf_counter()
        for _ in range(round(args.seconds * cv.CONTROL_HZ)):
            for pid in [pid for pid, end in ends.items() if sim.time >= end]:  # a new path from where it is
                traj = next_path(rng, terrain, sim.pedestrians[pid].pos[0, :2], SamplerConfig(duration=path_s))
                sim.update(pid, trajectory=traj)
                ends[pid] = sim.time + float(traj.times[-1])
            sim.step()
            states = sim.states()
            a = time.perf_counter()
            if rec is not None:
                rec.write_frame(sim.time, states)
            t_io += time.perf_counter() - a
        wall = time.perf_counter() - start
        if rec is not None:
            rec.close()
        shutil.rmtree(tmp, ignore_errors=True)
        falls = sum(s.falls for s in sim.states())
        figures = sim.assist_figures()  # (a ShardedSimulation's timing comes with its figures)
        assist = figures if mode == "physics" and policy is not None else {}
        stages = {k: round(v, 3) for k, v in sim.timing.items() if k != "planner"}
        sim.close()
        results.append({
            "mode": mode, "pedestrians": n, "realtime_factor": round(args.seconds / wall, 3),
            "realtime_factor_with_planning": round(args.seconds / (wall + t_plan), 3), "falls": int(falls),
            **assist,
            "seconds": {"paths": round(t_paths, 3), "planner": round(t_plan, 3), **stages, "recording": round(t_io, 3),
                        "io": round(t_io, 3), "wall": round(wall, 3)},
        })  # fmt: skip
    report = {"results": results, "sim_seconds": args.seconds, "policy": name, "threads": args.threads,
              "processes": args.processes, "recording": bool(args.record), "seed": args.seed}  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for r in results:
            print(f"{r['pedestrians']:5d} {r['mode']:9s} pedestrians: realtime x{r['realtime_factor']}  {r['seconds']}")
    return 0


def _reliability(args: argparse.Namespace) -> int:
    from pacer_plus_core import reliability

    t0 = time.perf_counter()
    only = tuple(c.strip() for c in (args.channels or "").split(",") if c.strip())
    out = reliability.run_all(args.inputs, args.trials, args.churn, args.flood_seconds, args.soak_minutes,
                              args.soak_pedestrians, args.soak_mode == "physics", only)  # fmt: skip
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    if args.json:
        print(json.dumps(out))
        return 0
    for name, c in out["channels"].items():
        print(f"{name:<22} {c['inputs']:>6} inputs: {c['accepted']} accepted, {c['rejected']} rejected, "
              f"{c['crashes']} crashes, {c['hangs']} hangs, {c['silent_accepts']} silent accepts")  # fmt: skip
    for part in ("bag_kill", "disk_full", "flood", "churn", "soak"):
        print(f"{part:<22} {json.dumps(out[part])}")
    return 0
