"""Zero-action survival with the left and right legs unable to touch each other.

The walking body's legs collide: in 16 zero-action starts × 20 steps, 49 of 1,280 substeps have a
left–right leg contact (ankle–knee, ankle–ankle, knee–knee) of 120–225 N mean normal force.
"""
import os
import sys

import mujoco

sys.path.insert(0, os.path.dirname(__file__))
from zero_survival import zero_action_survival  # noqa: E402

LEG = ("Hip", "Knee", "Ankle", "Toe")


def no_leg_leg(m):
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or ""
        if name[:2] in ("L_", "R_") and name[2:] in LEG:
            m.geom_contype[g] = 2 if name[0] == "L" else 4
            m.geom_conaffinity[g] = 1


if __name__ == "__main__":
    print("legs collide", zero_action_survival(lambda m: None))
    print("legs pass through each other", zero_action_survival(no_leg_leg))
