"""A minutes-scale learning check: PPO on one straight walk, evaluated deterministically.

Trains the ``cpu`` configuration on the easiest tracking task there is (one 12 m straight walk on
flat ground, whole body tracked, reference-state initialisation) and evaluates the deterministic
policy from fixed start frames before and after: mean survival (control steps, out of
``--eval-steps``), mean imitation reward ``jpos`` over the frames alive and the imitation return
(``jpos`` summed over the frames alive, per episode). The assist is held at ``env.assist`` (no
curriculum: ``ppo.assist_decay=0``) and every evaluation runs at it, so the curve measures the
policy and not the curriculum; with an assist, ``unassisted_survival_steps`` says how much of it
carries over to no help. Used by the trainer issue's slow test and for
``training/lab/LOG.md``; prints one JSON object with the curve.

    python -m pacer_plus_core.training.learning_check --iterations 100 --set env.assist=0.4
"""

from __future__ import annotations

import argparse
import contextlib
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.planner import plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training.config import load_config, override
from pacer_plus_core.training.runner import Trainer
from pacer_plus_core.trajectory import Trajectory

EASY = ["env.num_envs=32", "env.terrain=flat", "env.termination.max_joint_error=10",
        "env.termination.episode_steps=150", "ppo.assist_decay=0"]  # the assist stays where it is set
WHOLE_BODY = MaskSampler(probs=(("whole", 1.0),), switch_range=(1e6, 1e6 + 1))


def learning_check(iterations: int = 100, overrides: list[str] | tuple[str, ...] = (), eval_every: int = 50,
                   eval_steps: int = 90, log=None, out: Path | None = None) -> dict:  # fmt: skip
    """Train on the easy task and return ``{"overrides", "wall_s", "curve": [...]}``.

    Args:
        out: keep the trainer's checkpoint (and training record) here at every evaluation, so that a
            ``pacer-plus train --init OUT`` run can start from the check's policy; a temporary
            directory otherwise.
    """
    cfg = override(load_config("cpu", EASY + list(overrides)), "env.masks", WHOLE_BODY)
    terrain = make_terrain("flat")
    walk = plan(Trajectory.from_waypoints(np.array([[-6.0, 0.0], [6.0, 0.0]]), speed=1.2), height_fn=terrain)
    env = PedestrianEnv(cfg.env, pool=pool_from_plans([walk]), terrain=terrain)
    starts = np.linspace(0, len(env.pool.hinge) - eval_steps - 3, cfg.env.num_envs).astype(np.int64)
    def check(trainer: Trainer) -> dict:
        scores = trainer.evaluate(eval_steps, starts, cfg.env.assist)
        if cfg.env.assist > 0:  # does what was learned with help carry over to no help?
            scores["unassisted_survival_steps"] = trainer.evaluate(eval_steps, starts, 0.0)["survival_steps"]
        return scores

    with tempfile.TemporaryDirectory() if out is None else contextlib.nullcontext(out) as where:
        trainer = Trainer(cfg, Path(where), env=env)
        curve = [{"iteration": 0, "samples": 0, **check(trainer)}]
        t0 = time.perf_counter()
        for it in range(1, iterations + 1):
            trainer.iterate()
            if it % eval_every == 0 or it == iterations:
                curve.append({"iteration": it, "samples": trainer.progress.samples, **check(trainer)})
                if out is not None:
                    trainer.save()
                if log is not None:
                    log(json.dumps(curve[-1]))
    return {"overrides": EASY + list(overrides), "wall_s": round(time.perf_counter() - t0, 1), "curve": curve}


def main() -> None:
    """Run the check and print its JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--eval-every", type=int, default=50)
    ap.add_argument("--eval-steps", type=int, default=90)
    ap.add_argument("--set", action="append", default=[], help="extra dotted overrides")
    ap.add_argument("--out", type=Path, help="keep the trainer checkpoint here (for pacer-plus train --init)")
    args = ap.parse_args()
    print(json.dumps(learning_check(args.iterations, args.set, args.eval_every, args.eval_steps,
                                    log=lambda s: print(s, flush=True), out=args.out)))  # fmt: skip


if __name__ == "__main__":
    main()
