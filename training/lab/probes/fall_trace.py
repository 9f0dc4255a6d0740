"""Probe: how a policy falls in one standard-suite case, frame by frame.

Runs the case falls-only and prints, for each frame in ``[FIRST, LAST)``, the reference's ground
speed and heading rate, the pelvis height beside the reference's, the pelvis up-axis z (1: upright),
the pelvis's distance from the reference and the assist force; stops at the fall.

    python training/lab/probes/fall_trace.py CASE FIRST LAST [POLICY] [--assist X]
"""

import argparse

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.env.rewards import Termination
from pacer_plus_core.policy import SHIPPED_POLICY, Policy


def main() -> None:
    """Print the frame table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("first", type=int)
    ap.add_argument("last", type=int)
    ap.add_argument("policy", nargs="?", default=None)
    ap.add_argument("--assist", type=float, default=None)
    args = ap.parse_args()
    policy = Policy(args.policy or SHIPPED_POLICY)
    if args.assist is not None:
        policy.assist = args.assist
    case = next(c for c in ev.load_suite("standard") if c.name == args.case)
    terrain, _, mask, result = ev.plan_case(case, None)
    ref = result.reference
    step = np.diff(ref.root_pos[:, :2], axis=0)
    speed = np.linalg.norm(step, axis=1) * ref.fps
    yaw_rate = np.diff(np.unwrap(np.arctan2(step[:, 1], step[:, 0]))) * ref.fps
    env, obs = ev.case_env(policy, terrain, mask, result, ref.num_frames - 1, "falls")
    for t in range(min(args.last, ref.num_frames - 2)):
        r = env.step(policy(obs))
        obs = r.obs
        if t >= args.first:
            pos, quat = env.body_poses()
            q = quat[0, 0]
            up = 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2)
            err = np.linalg.norm(pos[0, 0, :2] - ref.root_pos[t + 1, :2])
            end = Termination(int(r.reason[0])).name if r.reason[0] else ""
            print(f"{t:4d} speed {speed[t]:.2f} yaw_rate {yaw_rate[min(t, len(yaw_rate) - 1)]:+6.2f} "
                  f"pelvis_z {pos[0, 0, 2]:.3f} ref_z {ref.root_pos[t + 1, 2]:.3f} up {up:.3f} err {err:.3f} "
                  f"force {env.assist_force[0]:4.0f} {end}")  # fmt: skip
        if r.reason[0]:
            break


if __name__ == "__main__":
    main()
