"""Benchmark: the kinematic planner on 20 seeded random pedestrian trajectories.

    .venv/bin/python benchmarks/bench_planner.py [--seeds 20] [--json]

Reports mean/max root xy error to the trajectory, foot skating of the planned motion against the
source clips it played (each source clip's own skating, weighted by how many frames were taken
from it), the largest joint angular acceleration (pose pops), jitter, and planning cost per frame.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from pacer_plus_core.planner import evaluate_plan, plan
from pacer_plus_core.planner.database import default_database
from pacer_plus_core.planner.planner import PlannerConfig
from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory


def run(seeds: int, config: PlannerConfig = PlannerConfig(), first_seed: int = 0) -> dict[str, float]:
    db = default_database(config.styles)
    plan(sample_trajectory(np.random.default_rng(first_seed), SamplerConfig(duration=2.0)), config=config, database=db)
    rows, cost, frames = [], 0.0, 0  # (after a first plan: the compiled kernels load once per process)
    for seed in range(first_seed, first_seed + seeds):
        traj = sample_trajectory(np.random.default_rng(seed), SamplerConfig(duration=20.0))
        t0 = time.perf_counter()
        result = plan(traj, config=config, database=db)
        cost += time.perf_counter() - t0
        frames += result.reference.num_frames
        rows.append(evaluate_plan(result, db))
    keys = rows[0].keys()
    out = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    out["root_error_max_m"] = float(np.max([r["root_error_max_m"] for r in rows]))
    out["max_joint_ang_acc_rad_s2"] = float(np.max([r["max_joint_ang_acc_rad_s2"] for r in rows]))
    out["ms_per_frame"] = 1000.0 * cost / frames
    out["skating_ratio_to_source"] = out["foot_skating"] / out["source_foot_skating"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first..first+seeds-1 (default 0)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    res = run(args.seeds, first_seed=args.first_seed)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v:.4f}")


if __name__ == "__main__":
    main()
