"""Learning check at another physics rate (and optionally hinge armature), with MuJoCo's default
contacts as in the session-5 probes: sets ``env.physics`` and patches the armature constant.

    .venv/bin/python training/probes/physics_rate.py SUBSTEPS [ARMATURE] -- [learning_check args...]
"""
import sys

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid import mjcf

split = sys.argv.index("--")
head, rest = sys.argv[1:split], sys.argv[split + 1 :]
physics = mjcf.PhysicsConfig.legacy(cv.CONTROL_HZ * int(head[0]))
rest += [f"--set=env.physics.{k}={v}" for k, v in vars(physics).items()]
if len(head) > 1:
    mjcf.ARMATURE = float(head[1])
sys.argv = [sys.argv[0]] + rest
from pacer_plus_core.training import learning_check  # noqa: E402

learning_check.main()
