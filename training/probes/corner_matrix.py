"""Probe: which corners can a policy walk? A grid of single-corner paths on flat ground.

Each path: 4 m straight, one corner of ANGLE degrees, 4 m straight, at one speed; planned with
the default planner (or ``PlannerConfig`` fields given as ``field:value``), the whole body
tracked, falls only, from frame 0. Printed: the frame of the fall relative to the frame the path
reaches the corner ('-' = up to the end).

    python training/probes/corner_matrix.py POLICY [--no-leg-contacts] [field:value ...]

``--no-leg-contacts``: the left and right leg geoms pass through each other (a changed plant,
the policy as it is).
"""

import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.env import pedestrian_env as pe
from pacer_plus_core.planner import plan
from pacer_plus_core.planner.planner import PlannerConfig
from pacer_plus_core.policy import Policy
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory

ANGLES = (45, 90, 135, 180)
SPEEDS = (0.6, 1.0, 1.4)
LEG = 4.0


def corner_plan(angle: float, speed: float, cfg: PlannerConfig = PlannerConfig()):
    """``(terrain, mask, plan, corner frame)``: flat ground, whole body, LEG m, a corner of ``angle``°, LEG m."""
    terrain = make_terrain("flat")
    a = np.radians(180 - angle)  # the second leg's direction
    pts = np.array([[-LEG, 0.0], [0.0, 0.0], [-LEG * np.cos(a), LEG * np.sin(a)]])
    result = plan(Trajectory.from_waypoints(pts, speed=speed), height_fn=terrain, config=cfg)
    return terrain, np.ones(24, dtype=bool), result, int(round(LEG / speed * 30))


def main():
    policy = Policy(sys.argv[1])
    args = sys.argv[2:]
    if "--no-leg-contacts" in args:
        args.remove("--no-leg-contacts")
        original = pe.scene_model
        from leg_contacts import no_leg_leg  # the session-5 probe's edit of the model (in place)

        def without_leg_contacts(*a, **k):
            model = original(*a, **k)
            no_leg_leg(model)
            return model

        pe.scene_model = without_leg_contacts
    fields = {}
    for item in args:
        key, _, val = item.partition(":")
        fields[key] = type(getattr(PlannerConfig(), key))(float(val))
    cfg = PlannerConfig(**fields)
    print(f"fall frame after the corner (falls only, whole body){' ' + str(fields) if fields else ''}")
    print("speed  " + "  ".join(f"{a:>5d}°" for a in ANGLES))
    ups = 0
    for speed in SPEEDS:
        cells = []
        for angle in ANGLES:
            terrain, mask, result, corner = corner_plan(angle, speed, cfg)
            frames = result.reference.num_frames
            env, obs = ev.case_env(policy, terrain, mask, result, steps=frames - 1, stops="falls")
            fall = None
            for k in range(frames - 2):
                r = env.step(policy(obs))
                if r.reason[0] != 0:
                    fall = k + 1
                    break
                obs = r.obs
            ups += fall is None
            cells.append(f"{'-' if fall is None else f'{fall - corner:+d}':>6s}")
        print(f"{speed:5.1f}  " + "  ".join(cells), flush=True)
    print(f"up to the end: {ups} / {len(ANGLES) * len(SPEEDS)}")


if __name__ == "__main__":
    main()
