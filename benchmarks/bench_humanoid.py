"""Benchmark: mj_step rate of the pedestrian body standing and lying, and ground-contact quality.

Not part of the test suite. Run:  .venv/bin/python benchmarks/bench_humanoid.py [--json]

For each physics (60 Hz and 120 Hz with MuJoCo's default contacts, as older policy files record, and
the default 240 Hz with its stiffer contact; all 30 Hz control) it reports:
* steps/s of a single MjData on one thread, for the body standing on its feet (PD holding the
  rest pose, arms lowered) and lying on its back (many contacts);
* for standing: mean foot penetration (mm), RMS vertical foot velocity while it should be still
  (mm/s, chatter), and whether it is still upright after the run.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from pacer_plus_core.humanoid.body import BodyParams, Sex, design_body
from pacer_plus_core.humanoid.mjcf import PhysicsConfig, to_mjcf

ARMS_DOWN = {"L_Shoulder_x": -1.35, "R_Shoulder_x": 1.35}


def _standing(model: mujoco.MjModel) -> tuple[mujoco.MjData, np.ndarray]:
    data = mujoco.MjData(model)
    ctrl = np.zeros(model.nu)
    for name, value in ARMS_DOWN.items():
        data.qpos[model.joint(name).qposadr[0]] = value
        ctrl[model.actuator(name).id] = value
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data, ctrl


def _lying(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[2] = 0.12
    # Pitch back 90 degrees about y: lying on the back, head towards -x.
    data.qpos[3:7] = [np.cos(-np.pi / 4), 0.0, np.sin(-np.pi / 4), 0.0]
    mujoco.mj_forward(model, data)
    return data


def _rate(model: mujoco.MjModel, data: mujoco.MjData, seconds: float) -> tuple[float, float]:
    steps = int(seconds / model.opt.timestep)
    ncon = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
        ncon += data.ncon
    return steps / (time.perf_counter() - t0), ncon / steps


def _foot_quality(model: mujoco.MjModel, seconds: float) -> dict[str, float]:
    data, _ = _standing(model)
    foot_geoms = [model.geom(f"{s}_{b}_geom").id for s in "LR" for b in ("Ankle", "Toe")]
    foot_bodies = [model.body(f"{s}_Ankle").id for s in "LR"]
    pen, vz = [], []
    steps = int(seconds / model.opt.timestep)
    for k in range(steps):
        mujoco.mj_step(model, data)
        if k < steps // 3:  # let it settle first
            continue
        depth = [-c.dist for c in data.contact[: data.ncon] if c.geom2 in foot_geoms or c.geom1 in foot_geoms]
        pen.append(max(depth, default=0.0))
        vel = np.zeros(6)
        for b in foot_bodies:
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            vz.append(vel[5])
    upright = bool(data.xpos[model.body("Head").id][2] > 0.8 * 1.72)
    return {
        "foot_penetration_mm": 1000 * float(np.mean(pen)),
        "foot_vz_rms_mm_s": 1000 * float(np.sqrt(np.mean(np.square(vz)))),
        "upright_after_s": seconds if upright else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per measurement")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    spec = design_body(BodyParams(1.72, 68.0, Sex.MALE))
    results = []
    for physics in (PhysicsConfig.legacy(60.0), PhysicsConfig.legacy(120.0), PhysicsConfig()):
        substeps = physics.substeps
        model = mujoco.MjModel.from_xml_string(to_mjcf(spec, physics=physics))
        stand_rate, stand_con = _rate(model, _standing(model)[0], args.seconds)
        lie_rate, lie_con = _rate(model, _lying(model), args.seconds)
        row = {
            "physics_hz": round(1 / model.opt.timestep),
            "contact_timeconst_s": physics.contact_timeconst,
            "stand_steps_per_s": round(stand_rate),
            "stand_contacts": round(stand_con, 1),
            "lying_steps_per_s": round(lie_rate),
            "lying_contacts": round(lie_con, 1),
            "stand_control_steps_per_s": round(stand_rate / substeps),
            **{k: round(v, 2) for k, v in _foot_quality(model, args.seconds).items()},
        }
        results.append(row)
    if args.json:
        print(json.dumps(results, indent=2))
        return
    keys = list(results[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for row in results:
        print("| " + " | ".join(str(row[k]) for k in keys) + " |")


if __name__ == "__main__":
    main()
