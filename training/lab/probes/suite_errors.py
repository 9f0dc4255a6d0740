"""Probe: where and when a policy leaves the standard suite's bounds.

Runs each standard-suite case with the policy, the rollout stopped by falls only (tracking and
trajectory bounds off), and prints for each case: the first frame any tracked body is > 0.3 m from
the reference (the suite's stop) and which body, the first frame the mean tracked error is > 0.5 m
(PHC's rule), the fall frame, and the mean per-body error over the first second.

    python training/lab/probes/suite_errors.py POLICY [CASE ...]
"""

import sys

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import evaluation as ev
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.policy import Policy


def probe(case, policy):
    terrain, _, mask, result = ev.plan_case(case)
    ref = result.reference
    ref_pos, _ = forward_kinematics(ref.local_rot, ref.root_pos)
    env, obs = ev.case_env(policy, terrain, mask, result, steps=ref.num_frames - 1, stops="falls")
    errs, fall = [], None
    for k in range(ref.num_frames - 1):
        r = env.step(policy(obs))
        if r.reason[0] != 0:
            fall = k + 1
            break
        obs = r.obs
        pos, _ = env.body_poses()
        errs.append(np.linalg.norm(pos[0] - ref_pos[k + 1], axis=-1))
    e = np.array(errs)[:, mask]
    names = [n for n, m in zip(cv.BODY_NAMES, mask, strict=True) if m]
    over = np.nonzero((e > 0.3).any(axis=1))[0]
    first = int(over[0]) + 1 if len(over) else None
    who = names[int(np.argmax(e[over[0]]))] if len(over) else "-"
    mean_over = np.nonzero(e.mean(axis=1) > 0.5)[0]
    first_mean = int(mean_over[0]) + 1 if len(mean_over) else None
    worst = np.argsort(-e[:30].mean(axis=0))[:3]
    first_s = ", ".join(f"{names[i]} {e[:30, i].mean() * 1000:.0f}" for i in worst)
    print(f"{case.name:20s} per-body>0.3 at {first} ({who}); mean>0.5 at {first_mean}; fall at {fall}; "
          f"frames {ref.num_frames}; worst first 1 s (mm): {first_s}", flush=True)  # fmt: skip


def main():
    policy = Policy(sys.argv[1])
    wanted = set(sys.argv[2:])
    for case in ev.load_suite("standard"):
        if not wanted or case.name in wanted:
            probe(case, policy)


if __name__ == "__main__":
    main()
