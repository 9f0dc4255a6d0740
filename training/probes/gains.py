"""Zero-action survival on the learning-check walk with scaled PD gains (kd/kp kept)."""
import os, sys
sys.path.insert(0, os.path.dirname(__file__))
from zero_survival import zero_action_survival


def scaled(scale, dscale=1.0):
    def edit(m):
        dof = m.jnt_dofadr[m.actuator_trnid[:, 0]]
        m.actuator_gainprm[:, 0] *= scale
        m.actuator_biasprm[:, 1] *= scale
        m.dof_damping[dof] *= scale * dscale
    return edit


for s, d in [(0.5, 1), (0.75, 1), (1.0, 1), (0.5, 2), (1.0, 2), (1.0, 0.5)]:
    print(s, d, zero_action_survival(scaled(s, d)), flush=True)
