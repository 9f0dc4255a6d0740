"""``pacer-plus eval``: run an evaluation suite on a policy (or on the kinematic planner)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pacer_plus_core.cli.args import ASSIST, BOOST_HELP, integer


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``eval`` subcommand."""
    p = sub.add_parser("eval", help="run an evaluation suite (the paper's metrics)",
                       description="Plan every case of a suite and score it: the policy (the shipped one unless "
                       "--policy names another) runs in MuJoCo with the assist its file records; with --kinematic "
                       "the planner itself is scored (the baseline).")  # fmt: skip
    p.add_argument("--policy", type=Path, help="policy.safetensors to run in MuJoCo (default: the shipped policy)")
    p.add_argument("--kinematic", action="store_true",
                   help="score the planner's reference alone (a baseline and the upper bound of tracking)")
    p.add_argument("--suite", default="standard",
                   help="standard, street (single corners of 45-180 degrees at 0.6-1.4 m/s, stopping, standing) "
                   "or a YAML suite file")
    p.add_argument("--cases", help="comma-separated case names to run (default all)")
    p.add_argument("--stops", choices=("suite", "falls"), default="suite",
                   help="suite: the standard stop rules (default); falls: only a fall ends a case, a diagnostic "
                   "of how long a policy stays up (success is then no fall and PHC's 0.5 m mean rule)")
    p.add_argument("--repeats", type=integer(1, 100), default=1,
                   help="with --policy: run each case N times, repeats after the first starting with hinge "
                   "velocities perturbed by 0.01 rad/s (seeded); a 20 s rollout is chaotic, so single rollouts "
                   "rank policies noisily; the aggregate is over all runs, each row has its repeat (default 1)")
    p.add_argument("--assist", type=ASSIST, metavar="SCALE",
                   help="run the policy with this assist scale (0-1; 0 = unassisted physics) instead of the one "
                   "its file records; every row and the aggregate report the assist's pelvis force (mean, p95, "
                   "peak, share of body weight, duty) and the report its scale (assist)")
    p.add_argument("--assist-boost", type=ASSIST, metavar="SCALE", help=BOOST_HELP)
    p.add_argument("--out", type=Path, help="write report.json and table.md here")
    p.add_argument("--json", action="store_true", help="print the JSON report")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Evaluate and report."""
    from pacer_plus_core.evaluation import load_suite, markdown_table, plot_report, run_suite, strip_series
    from pacer_plus_core.runtime.session import DEFAULT_POLICY, resolve_policy

    cases = load_suite(args.suite)
    if args.cases:
        wanted = set(args.cases.split(","))
        unknown = wanted - {c.name for c in cases}
        if unknown:
            raise ValueError(f"unknown cases: {', '.join(sorted(unknown))}")
        cases = [c for c in cases if c.name in wanted]
    if args.policy is not None and args.kinematic:
        raise ValueError("give --policy FILE or --kinematic, not both")
    if not args.kinematic and args.policy is None and not DEFAULT_POLICY.is_file():
        raise ValueError(f"no shipped policy at {DEFAULT_POLICY}: give --policy FILE or --kinematic")
    for flag, value in (("--assist", args.assist), ("--assist-boost", args.assist_boost)):
        if value is not None and args.kinematic:
            raise ValueError(f"{flag} needs a policy (not --kinematic)")
    # the file with the overrides applied, as run, demo, replay, sumo and the node apply them
    policy = None if args.kinematic else resolve_policy(str(args.policy or DEFAULT_POLICY), args.assist,
                                                        args.assist_boost)  # fmt: skip
    full = run_suite(cases, policy, args.stops, args.repeats)
    report = strip_series(full)
    table = markdown_table(report)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "report.json").write_text(json.dumps(report, indent=2))
        (args.out / "table.md").write_text(table + "\n")
        report["plots"] = [str(p) for p in plot_report(full, args.out)]
    print(json.dumps(report, indent=2) if args.json else table)
    return 0
