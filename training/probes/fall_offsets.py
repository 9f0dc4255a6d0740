"""Probe: where the body is against its reference in the 1.5 s before each fall (falls only).

Per case of a suite (repeat 0): the pelvis offset from the reference pelvis along and across the
reference's direction of travel (m; along < 0: behind) 45 / 30 / 15 / 5 frames before the fall, the
reference pelvis speed there, its largest speed drop over the 2 s before, and the body's speed 0.5 s
before. Reads whether falls follow a lag (the body not keeping up with a slowing or turning
reference) or an overshoot (not braking). Session 21.

    python training/probes/fall_offsets.py POLICY [standard|street|FILE]
"""

import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.motion.clip import forward_kinematics
from pacer_plus_core.policy import Policy


def offsets(body_xy: np.ndarray, ref_xy: np.ndarray, fps: float, end: int) -> str:
    """The table row of one fall at frame ``end``: body against reference pelvis in the ground plane."""
    v = np.gradient(ref_xy, axis=0) * fps
    speed = np.linalg.norm(v, axis=1)
    out = []
    for back in (45, 30, 15, 5):
        f = max(end - back, 0)
        d = v[max(f - 8, 0) : f + 1].mean(axis=0)  # direction of travel over the 0.3 s before
        n = np.linalg.norm(d)
        e = body_xy[f] - ref_xy[f]
        along = float(e @ d / n) if n > 0.1 else float("nan")
        side = float((d[0] * e[1] - d[1] * e[0]) / n) if n > 0.1 else float("nan")
        out.append(f"-{back}: along {along:+.2f} side {side:+.2f} refspd {speed[f]:.2f}")
    drop = speed[max(end - 60, 0) : end].max() - speed[max(end - 10, 0) : end].min()
    body_speed = np.linalg.norm(np.gradient(body_xy, axis=0), axis=1) * fps
    return " | ".join(out) + f" | ref speed drop in 2 s {drop:.2f}, body speed at -15 {body_speed[max(end - 15, 0)]:.2f}"


def main() -> None:
    policy = Policy(sys.argv[1])
    for case in ev.load_suite(sys.argv[2] if len(sys.argv) > 2 else "standard"):
        row = ev.run_case(case, policy, stops="falls")
        if row["ended_by"] is None:
            print(f"{case.name:20s} up", flush=True)
            continue
        ref = ev.plan_case(case)[3].reference  # the same (deterministic) plan run_case tracked
        ref_pos, _ = forward_kinematics(ref.local_rot, ref.root_pos)
        series = row["_series"]
        end = row["frames"]  # the fall's frame: the body poses stop just before it
        print(f"{case.name:20s} fall {end:4d} | "
              f"{offsets(series['pos'][:, 0, :2], ref_pos[:, 0, :2], series['fps'], end)}", flush=True)


if __name__ == "__main__":
    main()
