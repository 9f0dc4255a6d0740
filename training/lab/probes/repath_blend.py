"""Runtime falls with and without the physics reference blend on a new path (``Simulation._apply_plan``).

Runs ``pacer-plus bench runtime`` in this process with the blend as shipped, or forced off
(``--no-blend``: the new plan's reference replaces the old one at once, the behaviour before the blend).

    python training/lab/probes/repath_blend.py [--no-blend] -- --pedestrians 20 --seconds 300 --path-seconds 20
"""

from __future__ import annotations

import sys

from pacer_plus_core.cli import main
from pacer_plus_core.runtime import simulation


def run(argv: list[str]) -> int:
    if "--no-blend" in argv:
        argv = [a for a in argv if a != "--no-blend"]
        apply_plan = simulation.Simulation._apply_plan

        def no_blend(self, p, result, offset_tick, blend=False):
            return apply_plan(self, p, result, offset_tick, blend=False)

        simulation.Simulation._apply_plan = no_blend
    rest = argv[argv.index("--") + 1 :] if "--" in argv else []
    return main(["bench", "runtime", "--json", "--no-record", *rest])


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:]))
