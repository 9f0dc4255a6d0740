"""Probe: where the runtime's long runs fall (the walks of ``pacer-plus bench runtime --path-seconds``).

Replays the bench's long run (20 physics pedestrians on the curb terrain, a new seeded random path
from where each stands every ``--path-seconds``; no bag) and prints, for every fall, the reference's
ground speed and heading rate over the second before it, the seconds since that pedestrian's path
began, how far the pelvis is from the curb's edge and the terrain height step under it, the pelvis
height beside the reference's and the assist force.

    python training/lab/probes/long_run_falls.py [POLICY] [--seed 1] [--seconds 300] [--planner FIELD=VALUE ...]

``--planner`` plans every path with other ``PlannerConfig`` fields (e.g. ``max_yaw_rate=2.0``).
"""

import argparse
import dataclasses

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import planner
from pacer_plus_core.policy import SHIPPED_POLICY, Policy
from pacer_plus_core.runtime import Simulation
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import SamplerConfig, next_path, sample_trajectory_on


def main() -> None:
    """Run the long run and print one line per fall."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy", nargs="?", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--path-seconds", type=float, default=20.0)
    ap.add_argument("--pedestrians", type=int, default=20)
    ap.add_argument("--planner", nargs="*", default=[], help="PlannerConfig fields, FIELD=VALUE")
    args = ap.parse_args()
    if args.planner:  # plan()'s and plan_many()'s default config, before the planning workers fork
        fields = {k: float(v) for k, v in (item.split("=") for item in args.planner)}
        for fn in (planner.plan, planner.plan_many):  # one by one, and a crowd's (add_many) at once
            defaults = list(fn.__defaults__)
            at = next(i for i, d in enumerate(defaults) if isinstance(d, planner.PlannerConfig))
            defaults[at] = dataclasses.replace(defaults[at], **fields)
            fn.__defaults__ = tuple(defaults)
    terrain = make_terrain("curb", seed=0, size=20.0)
    rng = np.random.default_rng(args.seed)
    cfg = SamplerConfig(duration=args.path_seconds)
    sim = Simulation(terrain, policy=Policy(args.policy or SHIPPED_POLICY))
    trajs = [sample_trajectory_on(rng, terrain, cfg) for _ in range(args.pedestrians)]  # the bench's order
    sim.add_many([{"pid": str(i), "trajectory": t, "mode": "physics"} for i, t in enumerate(trajs)])
    ends = {str(i): float(t.times[-1]) for i, t in enumerate(trajs)}
    began = dict.fromkeys(ends, 0.0)
    down = dict.fromkeys(ends, False)
    print("time  pid  since_path_s  ref_speed_mps(max 1 s)  ref_turn_rad_s(max 1 s)  step_under_pelvis_m  "
          "pelvis_z-ref_z  assist_n")
    for _ in range(round(args.seconds * cv.CONTROL_HZ)):
        for pid in [pid for pid, end in ends.items() if sim.time >= end]:
            traj = next_path(rng, terrain, sim.pedestrians[pid].pos[0, :2], cfg)
            sim.update(pid, trajectory=traj)
            ends[pid] = sim.time + float(traj.times[-1])
            began[pid] = sim.time
        sim.step()
        for pid, p in sim.pedestrians.items():
            fell = p.fallen_at is not None
            if fell and not down[pid]:
                f = sim._frame(p)
                ref = p.pool.body.pos[max(f - 30, 0) : f + 1, 0]
                step = np.diff(ref[:, :2], axis=0)
                speed = np.linalg.norm(step, axis=1) * cv.CONTROL_HZ
                heading = np.unwrap(np.arctan2(step[:, 1], step[:, 0]))
                turn = np.abs(np.diff(heading)) * cv.CONTROL_HZ if len(heading) > 1 else np.zeros(1)
                xy = p.pos[0, :2]
                ring = xy + 0.3 * np.stack([np.cos(a := np.linspace(0, 2 * np.pi, 12)), np.sin(a)], axis=1)
                heights = terrain.height_at(ring)
                print(f"{sim.time:6.1f} {pid:>4} {sim.time - began[pid]:8.1f} {speed.max():10.2f} {turn.max():10.2f} "
                      f"{heights.max() - heights.min():10.3f} {p.pos[0, 2] - p.pool.body.pos[f, 0, 2]:8.3f} "
                      f"{p.assist_force:8.1f}")  # fmt: skip
            down[pid] = fell
    figures = sim.assist_figures()
    print(f"falls {sim.falls}  assist_force_n {figures.get('assist_force_n')}")
    sim.close()


if __name__ == "__main__":
    main()
