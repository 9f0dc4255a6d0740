"""Score policy files on the ranking protocol of training/lab/LOG.md (2026-12-15 to 2026-12-17).

For each file: the standard suite under its own stops (mean frames within bounds, ``--bounds-repeats``
rollouts per case), the standard
suite falls-only with ``--repeats`` rollouts per case, and the 36-case wide probe suite falls-only
(``--wide-repeats`` rollouts per case); "45-case" is the falls-only mean of the standard nine and
the wide 36 (each case's mean over its repeats), weighted by case count. Repeats are
``evaluation.run_case(repeat=k)`` for k from ``--first-repeat`` on (k > 0: the start's hinge
velocities perturbed, seed k), so ``--first-repeat 2`` gives an independent second sample of a
score. Prints one JSON line per file and writes it to ``OUT_DIR/<stem>.json`` if given.

``--assist X`` runs every rollout with that virtual-assistant scale instead of the file's own;
``--symmetrize W`` scores the policy mixed with its left/right mirror, ``(1 - W) pi(o) + W M pi(M o)``
(``pacer_plus_core.env.mirror``; W = 0.5 is the symmetric part of the policy, 1 its mirror image).
``--within-only`` scores the standard and the wide suites under the suite's own stops only (mean
frames within bounds and successes over the 45 cases), the measure for policies that no longer fall.

    python training/lab/probes/score.py [--repeats 2] [--wide-repeats 1] [--first-repeat 0] \
        [--assist X] [--symmetrize W] [--within-only] [--out runs/scores] POLICY.safetensors...
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pacer_plus_core.env.mirror import mirrored
from pacer_plus_core.evaluation import load_suite, run_case
from pacer_plus_core.policy import Policy, check_assist

WIDE = Path(__file__).with_name("suite_wide.yaml")


def _frames(cases, policy, stops: str, repeats: int, first: int) -> tuple[list[float], int]:
    """Each case's mean frames over its repeats, and the number of successful rollouts."""
    means, wins = [], 0
    for c in cases:
        rows = [run_case(c, policy, stops, repeat=k) for k in range(first, first + repeats)]
        means.append(float(np.mean([r["frames"] for r in rows])))
        wins += sum(r["success"] for r in rows)
    return means, wins


class Symmetrized:
    """A policy mixed with its mirror image: ``(1 - w) pi(o) + w M pi(M o)``; else the policy."""

    def __init__(self, policy: Policy, weight: float):
        self.policy, self.weight = policy, weight

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        mirror = mirrored(self.policy, obs, self.policy.with_prior, len(self.policy.ref_preview))
        return (1.0 - self.weight) * self.policy(obs) + self.weight * mirror


def _setup(path: Path, assist: float | None, symmetrize: float = 0.0):
    """The policy (with ``assist`` if given), the standard and the wide cases."""
    policy = Policy(path)
    if assist is not None:
        policy.assist = check_assist(assist, "--assist")
    if symmetrize:
        policy = Symmetrized(policy, symmetrize)
    return policy, load_suite("standard"), load_suite(str(WIDE))


def score_within(path: Path, wide_repeats: int = 1, first: int = 0, bounds_repeats: int = 1,
                 assist: float | None = None, symmetrize: float = 0.0) -> dict:
    """The standard and wide suites under the suite's stops: frames within bounds and successes."""
    t0 = time.perf_counter()
    policy, std, wide_cases = _setup(path, assist, symmetrize)
    bounds, bound_wins = _frames(std, policy, "suite", bounds_repeats, first)
    wide, wide_wins = _frames(wide_cases, policy, "suite", wide_repeats, first)
    return {"policy": str(path), "samples": policy.samples, "assist": policy.assist, "symmetrize": symmetrize,
            "repeats": [bounds_repeats, wide_repeats, first],
            "within_bounds": round(float(np.mean(bounds)), 1), "within_bounds_cases": [round(v) for v in bounds],
            "standard_successes": bound_wins, "standard_rollouts": len(std) * bounds_repeats,
            "wide_within_bounds": round(float(np.mean(wide)), 1), "wide_successes": wide_wins,
            "wide_rollouts": len(wide_cases) * wide_repeats,
            "case45_within": round((9 * float(np.mean(bounds)) + 36 * float(np.mean(wide))) / 45, 1),
            "seconds": round(time.perf_counter() - t0)}  # fmt: skip


def score(path: Path, repeats: int, wide_repeats: int = 1, first: int = 0, bounds_repeats: int = 1,
          assist: float | None = None, symmetrize: float = 0.0) -> dict:
    t0 = time.perf_counter()
    policy, std, wide_cases = _setup(path, assist, symmetrize)
    bounds, bound_wins = _frames(std, policy, "suite", bounds_repeats, first if bounds_repeats > 1 else 0)
    falls, _ = _frames(std, policy, "falls", repeats, first)
    wide, wide_wins = _frames(wide_cases, policy, "falls", wide_repeats, first)
    gesture = [v for v, c in zip(wide, wide_cases, strict=True) if c.content]
    walk = [v for v, c in zip(wide, wide_cases, strict=True) if not c.content]
    return {"policy": str(path), "samples": policy.samples, "assist": policy.assist, "symmetrize": symmetrize,
            "repeats": [repeats, wide_repeats, first, bounds_repeats],
            "within_bounds": round(float(np.mean(bounds)), 1), "standard_successes": bound_wins,
            "falls_only": round(float(np.mean(falls)), 1), "falls_only_cases": [round(v) for v in falls],
            "wide": round(float(np.mean(wide)), 1), "wide_gesture": round(float(np.mean(gesture)), 1),
            "wide_walk": round(float(np.mean(walk)), 1), "wide_successes": wide_wins,
            "case45": round((9 * float(np.mean(falls)) + 36 * float(np.mean(wide))) / 45, 1),
            "seconds": round(time.perf_counter() - t0)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=2, help="standard-suite falls-only rollouts per case")
    ap.add_argument("--wide-repeats", type=int, default=1, help="wide-suite rollouts per case")
    ap.add_argument("--bounds-repeats", type=int, default=1,
                    help="standard-suite rollouts per case under the suite's stops (1: the unperturbed one)")
    ap.add_argument("--first-repeat", type=int, default=0, help="first repeat index (seed of the perturbation)")
    ap.add_argument("--assist", type=float, help="virtual-assistant scale for every rollout (default: the file's)")
    ap.add_argument("--symmetrize", type=float, default=0.0,
                    help="score (1 - W) pi(o) + W M pi(M o), the policy mixed with its mirror image")
    ap.add_argument("--within-only", action="store_true",
                    help="both suites under the suite's stops only (frames within bounds, successes)")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    for p in args.policies:
        if args.within_only:
            row = score_within(p, args.wide_repeats, args.first_repeat, args.bounds_repeats, args.assist,
                               args.symmetrize)
        else:
            row = score(p, args.repeats, args.wide_repeats, args.first_repeat, args.bounds_repeats, args.assist,
                        args.symmetrize)
        print(json.dumps(row), flush=True)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            tag = "" if (args.wide_repeats, args.first_repeat, args.bounds_repeats) == (1, 0, 1) else (
                f"_w{args.wide_repeats}_r{args.first_repeat}_b{args.bounds_repeats}")
            tag += "" if args.assist is None else f"_a{args.assist:g}"
            tag += "" if not args.symmetrize else f"_sym{args.symmetrize:g}"
            tag += "_within" if args.within_only else ""
            (args.out / f"{p.stem}{tag}.json").write_text(json.dumps(row, indent=1))


if __name__ == "__main__":
    main()
