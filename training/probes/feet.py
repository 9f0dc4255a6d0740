"""Zero-action survival on the learning-check walk with foot-geometry variants."""
import os, sys
import mujoco
sys.path.insert(0, os.path.dirname(__file__))
from zero_survival import zero_action_survival


def variant(name):
    def edit(m):
        for g in range(m.ngeom):
            b = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or ""
            if name == "no_toe_contact" and "Toe" in b:
                m.geom_contype[g] = 0; m.geom_conaffinity[g] = 0
            if name == "toe_lower_friction" and "Toe" in b:
                m.geom_friction[g, 0] = 0.3
            if name == "foot_friction_0.6" and ("Toe" in b or "Ankle" in b):
                m.geom_friction[g, 0] = 0.6
            if name == "short_heel" and "Ankle" in b and m.geom_type[g] == 6:
                m.geom_size[g, 0] *= 0.8; m.geom_pos[g, 0] += 0.02
    return edit


for v in ["none", "no_toe_contact", "toe_lower_friction", "foot_friction_0.6", "short_heel"]:
    print(v, zero_action_survival(variant(v)), flush=True)
