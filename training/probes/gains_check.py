"""The learning check with the leg PD gains scaled (kp and kd together; torque limits kept).

    .venv/bin/python training/probes/gains_check.py SCALE [learning_check args...]
"""
import sys

from pacer_plus_core.humanoid import body

scale = float(sys.argv[1])
g = body.DEFAULT_GAINS[body.GainGroup.LEGS]
body.DEFAULT_GAINS[body.GainGroup.LEGS] = body.Gains(g.kp * scale, g.kd * scale, g.force_limit)
sys.argv = [sys.argv[0]] + sys.argv[2:]
from pacer_plus_core.training import learning_check  # noqa: E402

learning_check.main()
