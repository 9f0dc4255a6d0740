"""Score policy files on the ranking protocol of training/LOG.md (sessions 8-10).

For each file: the standard suite under its own stops (mean frames within bounds), the standard
suite falls-only with ``--repeats`` rollouts per case, and the 36-case wide probe suite falls-only;
"45-case" is the falls-only mean of the standard nine (over their repeats) and the wide 36, weighted
by case count. Prints one JSON line per file and writes it to ``OUT_DIR/<stem>.json`` if given.

    python training/probes/score.py [--repeats 2] [--out runs/scores] POLICY.safetensors...
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pacer_plus_core.evaluation import load_suite, run_suite
from pacer_plus_core.policy import Policy

WIDE = Path(__file__).with_name("suite_wide.yaml")


def score(path: Path, repeats: int) -> dict:
    policy = Policy(path)
    t0 = time.perf_counter()
    std = load_suite("standard")
    bounds = run_suite(std, policy, "suite")["cases"]
    falls = run_suite(std, policy, "falls", repeats=repeats)["cases"]
    wide = run_suite(load_suite(str(WIDE)), policy, "falls")["cases"]
    falls_case = [np.mean([r["frames"] for r in falls if r["case"] == c.name]) for c in std]
    gesture = [r["frames"] for r, c in zip(wide, load_suite(str(WIDE)), strict=True) if c.content]
    walk = [r["frames"] for r, c in zip(wide, load_suite(str(WIDE)), strict=True) if not c.content]
    wide_mean = float(np.mean([r["frames"] for r in wide]))
    return {"policy": str(path), "samples": policy.samples,
            "within_bounds": round(float(np.mean([r["frames"] for r in bounds])), 1),
            "standard_successes": sum(r["success"] for r in bounds),
            "falls_only": round(float(np.mean(falls_case)), 1),
            "falls_only_cases": [round(float(v)) for v in falls_case],
            "wide": round(wide_mean, 1), "wide_gesture": round(float(np.mean(gesture)), 1),
            "wide_walk": round(float(np.mean(walk)), 1), "wide_successes": sum(r["success"] for r in wide),
            "case45": round((9 * float(np.mean(falls_case)) + 36 * wide_mean) / 45, 1),
            "seconds": round(time.perf_counter() - t0)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    for p in args.policies:
        row = score(p, args.repeats)
        print(json.dumps(row), flush=True)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            (args.out / f"{p.stem}.json").write_text(json.dumps(row, indent=1))


if __name__ == "__main__":
    main()
