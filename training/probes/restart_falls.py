"""Probe: are a policy's falls on the standard suite events in the reference or drift since the start?

Each standard case is run falls-only (tracking and trajectory bounds off) from several start
frames of the same planned reference (reference-state initialisation there). If the falls come at
the same reference frame whatever the start, a stretch of the reference is what the policy cannot
do; if they come a similar time after each start, it is drift the policy does not correct.

    python training/probes/restart_falls.py POLICY [START_FRAME ...]   (default 0 90 180 270)
"""

import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.policy import Policy


def falls(case, policy, starts):
    """Fall frame (reference frame index) for each start, None where it stays up to the end."""
    terrain, _, mask, result = ev.plan_case(case)
    frames = result.reference.num_frames
    env, _ = ev.case_env(policy, terrain, mask, result, steps=frames, stops="falls")
    out = []
    for start in starts:
        obs = env.reset(frames=np.array([start]))
        env.mask[:] = mask
        fall = None
        for k in range(frames - 2 - start):
            r = env.step(policy(obs))
            if r.reason[0] != 0:
                fall = start + k + 1
                break
            obs = r.obs
        out.append(fall)
    return out


def main():
    policy = Policy(sys.argv[1])
    starts = [int(s) for s in sys.argv[2:]] or [0, 90, 180, 270]
    print("case                 " + "  ".join(f"start {s:3d}" for s in starts) + "   (fall frame; '-' = up to the end)")
    for case in ev.load_suite("standard"):
        got = falls(case, policy, starts)
        cells = "  ".join(f"{'-' if g is None else g:>9}" for g in got)
        print(f"{case.name:20s} {cells}", flush=True)


if __name__ == "__main__":
    main()
