"""Probe: does a planner setting change where a policy falls on the standard suite (no retraining)?

The policy's falls sit at the references' sharp turns (``restart_falls.py``, session 16). Each
variant re-plans every standard case with other ``PlannerConfig`` fields (e.g. the database
without the ``turn`` clips, so corners are walked instead of pivoted) and runs the policy on it,
suite stops and falls only, from frame 0. Printed per case: the reference pelvis's largest yaw rate
(9-frame mean, deg/s), the planner's own mean root error (m), and the frames alive.

    python training/probes/planner_variants.py [--suite standard|street|FILE] POLICY [VARIANT ...]
    VARIANT: default | noturn | NAME=field:value,field:value (PlannerConfig fields; styles as a+b+c)
"""

import dataclasses
import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core import planner as pl
from pacer_plus_core.planner.planner import PlannerConfig
from pacer_plus_core.policy import Policy

PRESETS = {"default": {}, "noturn": {"styles": ("walk", "jog", "run", "idle")}}


def parse(spec: str) -> tuple[str, dict]:
    if spec in PRESETS:
        return spec, PRESETS[spec]
    name, _, body = spec.partition("=")
    fields = {}
    for item in body.split(","):
        key, _, val = item.partition(":")
        kind = type(getattr(PlannerConfig(), key))
        if key == "styles":
            fields[key] = tuple(val.split("+"))
        elif kind is bool:  # bool("0") is True
            fields[key] = val.lower() in ("1", "true", "yes")
        else:
            fields[key] = kind(val)
    return name, fields


def yaw_rate_max(result) -> float:
    """Largest 9-frame mean yaw rate of the reference pelvis (deg/s)."""
    from pacer_plus_core import rotations as rot

    q = result.reference.local_rot[:, 0]
    fwd = rot.quat_apply(q, np.array([1.0, 0.0, 0.0]))
    yaw = np.unwrap(np.arctan2(fwd[:, 1], fwd[:, 0]))
    rate = np.abs(np.convolve(np.diff(yaw), np.ones(9) / 9, mode="valid")) * result.reference.fps
    return float(np.degrees(rate.max()))


def main():
    args = sys.argv[1:]
    suite = "standard"
    if args[:1] == ["--suite"]:
        suite, args = args[1], args[2:]
    policy = Policy(args[0])
    variants = [parse(s) for s in args[1:]] or [parse("default"), parse("noturn")]
    for name, fields in variants:
        cfg = dataclasses.replace(PlannerConfig(), **fields)
        print(f"== {name} {fields}")
        print("case                 yaw°/s  plan_err  suite  falls  planned")
        tot = np.zeros(2)
        cases = ev.load_suite(suite)
        for case in cases:
            _, _, _, result = ev.plan_case(case, cfg)
            err = pl.evaluate_plan(result)["root_error_mean_m"]
            a = ev.run_case(case, policy, stops="suite", planner=cfg)
            b = ev.run_case(case, policy, stops="falls", planner=cfg)
            tot += a["frames"], b["frames"]
            print(f"{case.name:20s} {yaw_rate_max(result):6.0f}  {err:8.3f}  {a['frames']:5d}  {b['frames']:5d}  "
                  f"{a['frames_planned']:7d}", flush=True)
        print(f"mean frames: suite {tot[0] / len(cases):.1f}  falls {tot[1] / len(cases):.1f}")


if __name__ == "__main__":
    main()
