"""Probe: a policy file under another assist form, scored on a suite falls-only.

Multiplies the file's recorded assist gains and caps (``policy.ASSIST_GAINS``) by the factors given
as JSON, optionally sets the scale, and prints the suite's success and assist figures.

    python training/lab/probes/assist_form.py '{"assist_kp_up": 1200, ...}' [--scale 0.4]
        [--times] [--suite standard|street|FILE.yaml] [--repeats N] [--policy P]

Without ``--times`` the JSON values replace the gains; with it they multiply them.
"""

import argparse
import json
from pathlib import Path

from pacer_plus_core.evaluation import load_suite, run_suite
from pacer_plus_core.policy import SHIPPED_POLICY, Policy

KEYS = ("success_rate", "assist_force_n", "assist_force_bw", "assist_force_p95_n", "traj_error_m")


def main() -> None:
    """Score one assist form."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gains", help="JSON object of ASSIST_GAINS fields")
    ap.add_argument("--scale", type=float, default=None)
    ap.add_argument("--times", action="store_true")
    ap.add_argument("--suite", default="standard")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--policy", default=None)
    args = ap.parse_args()
    policy = Policy(args.policy or SHIPPED_POLICY)
    if args.scale is not None:
        policy.assist = args.scale
    for k, v in json.loads(args.gains).items():
        policy.assist_gains[k] = policy.assist_gains.get(k, 0.0) * v if args.times else float(v)
    suite = Path(args.suite) if args.suite.endswith(".yaml") else args.suite
    report = run_suite(load_suite(suite), policy, "falls", args.repeats)
    for c in report["cases"]:
        print(f"  {c['case']:<22} {'ok' if c['success'] else (c['ended_by'] or 'bound'):<8} {c['frames']}")
    print(json.dumps({k: report["aggregate"].get(k) for k in KEYS}))


if __name__ == "__main__":
    main()
