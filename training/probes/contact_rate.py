"""Probe: ground penetration against the physics rate and the contact's softness (session 15).

Patches the physics rate (``conventions.PHYSICS_SUBSTEPS``) and the compiled scene's contact
parameters (every geom's ``solref`` time constant and damping ratio, ``margin``, optionally
``solimp`` and ``refsafe`` off), then either

- ``--drop``: drops the body, held by its PD at the rest pose, from 5 / 20 / 40 cm onto flat ground
  and prints the highest pelvis rise above its resting height after the first impact (a stable
  contact gives millimetres; an unstable one bounces), and the lowest sole point at rest; or
- ``--policy FILE``: runs the standard suite (one rollout per case, the suite's stops and falls
  only) and prints penetration, floating (PhysDiff's 5 mm tolerance), foot sliding and frames, as
  the suite computes them; and the environment's step time.

    python training/probes/contact_rate.py --substeps 8 --solref 0.0083 --margin 0.002 --drop
    python training/probes/contact_rate.py --substeps 8 --solref 0.0083 --policy training/runs/gm15a/policy.safetensors

With ``-- SCORE_ARGS`` it patches the same way and then runs ``score.py SCORE_ARGS`` (the ranking
protocol under the patched physics).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv


def physics_of(args):
    from pacer_plus_core.humanoid.mjcf import MUJOCO_CONTACT_TIMECONST, PhysicsConfig

    return PhysicsConfig(substeps=args.substeps, contact_timeconst=args.solref or MUJOCO_CONTACT_TIMECONST,
                         refsafe=not args.norefsafe)  # fmt: skip


def patch(args) -> None:
    """Run every policy with the probe's physics instead of the physics its file records; and
    apply the margin / solimp settings to every compiled scene."""
    from pacer_plus_core.env import pedestrian_env, scene
    from pacer_plus_core.policy import Policy

    physics = physics_of(args)
    overrides = Policy.env_overrides
    Policy.env_overrides = lambda self: {**overrides(self), "physics": physics}
    inner = scene.scene_model

    def scene_model(*a, **k):
        model = inner(*a, **k)
        if args.margin is not None:
            model.geom_margin[:] = args.margin
        if args.solimp is not None:
            model.geom_solimp[:, :3] = args.solimp
        if args.cone == "elliptic":
            model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        if args.noslip:
            model.opt.noslip_iterations = args.noslip
        return model

    scene.scene_model = scene_model
    pedestrian_env.scene_model = scene_model


def drop(args) -> dict:
    from pacer_plus_core.env import scene
    from pacer_plus_core.humanoid.body import BodyParams, design_body
    from pacer_plus_core.terrain import make_terrain

    model = scene.scene_model(design_body(BodyParams()), make_terrain("flat"), physics=physics_of(args))
    out = {}
    for h in (0.05, 0.2, 0.4):
        data = mujoco.MjData(model)
        mujoco.mj_resetData(model, data)
        data.qpos[:2] = 0.0
        mujoco.mj_forward(model, data)
        low = min(data.geom_xpos[g][2] - model.geom_size[g][2] for g in range(1, model.ngeom))
        data.qpos[2] += -low + h  # lowest geom centre-minus-half-size a height h above the ground
        mujoco.mj_forward(model, data)
        z_release = float(data.qpos[2])
        rest_steps = int(3.0 / model.opt.timestep)
        z = np.empty(rest_steps)
        for k in range(rest_steps):
            mujoco.mj_step(model, data)
            z[k] = data.qpos[2]
        z0 = z_release
        first_low = int(np.argmin(z[: int(1.0 / model.opt.timestep)]))
        rise = float(z[first_low:].max() - z0)  # > 0: higher than it was released from (energy gained)
        contact_d = [data.contact[i].dist for i in range(data.ncon)]
        out[f"drop_{h * 100:g}cm"] = {"rise_above_release_mm": round(rise * 1000, 1),
                                      "pelvis_end_m": round(float(z[-1]), 3),
                                      "rest_min_contact_dist_mm": round(1000 * min(contact_d), 2) if contact_d else None}  # fmt: skip
    return out


def suite(args) -> dict:
    from pacer_plus_core.evaluation import load_suite, run_case
    from pacer_plus_core.policy import Policy

    policy = Policy(args.policy)
    out = {}
    for stops in ("suite", "falls"):
        rows = []
        t0 = time.perf_counter()
        steps = 0
        for case in load_suite("standard"):
            r = run_case(case, policy, stops=stops)
            steps += r["frames"]
            rows.append(r)
        wall = time.perf_counter() - t0
        out[stops] = {"frames": round(float(np.mean([r["frames"] for r in rows])), 1),
                      "penetration_mm": round(float(np.mean([r["penetration_mm"] for r in rows])), 3),
                      "floating_mm": round(float(np.mean([r["fl_mm"] for r in rows])), 3),
                      "fs_mm": round(float(np.mean([r["fs_mm"] for r in rows])), 2),
                      "ms_per_control_step": round(1000 * wall / steps, 2),
                      "per_case": {r["case"]: [r["frames"], round(r["penetration_mm"], 2)] for r in rows}}  # fmt: skip
    return out


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    rest = None
    if "--" in argv:
        k = argv.index("--")
        argv, rest = argv[:k], argv[k + 1 :]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--substeps", type=int, default=cv.PHYSICS_SUBSTEPS)
    ap.add_argument("--solref", type=float, default=None, help="contact time constant (s); default: MuJoCo's 0.02")
    ap.add_argument("--margin", type=float, default=None, help="geom margin (m); default: the model's")
    ap.add_argument("--solimp", type=float, nargs=3, default=None)
    ap.add_argument("--norefsafe", action="store_true")
    ap.add_argument("--cone", choices=("pyramidal", "elliptic"), default="pyramidal")
    ap.add_argument("--noslip", type=int, default=0, help="MuJoCo noslip iterations (0: off)")
    ap.add_argument("--drop", action="store_true")
    ap.add_argument("--policy")
    args = ap.parse_args(argv)
    patch(args)
    if rest is not None:
        sys.path.insert(0, str(Path(__file__).parent))
        import score

        sys.argv = ["score.py", *rest]
        score.main()
        return
    res = {"substeps": args.substeps, "solref": args.solref, "margin": args.margin,
           "solimp": args.solimp, "refsafe": not args.norefsafe, "cone": args.cone, "noslip": args.noslip}  # fmt: skip
    if args.drop:
        res.update(drop(args))
    if args.policy:
        res.update(suite(args))
    json.dump(res, sys.stdout)
    print()


if __name__ == "__main__":
    main()
