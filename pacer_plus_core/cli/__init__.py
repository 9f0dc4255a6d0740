"""The ``pacer-plus`` command line: one subcommand per job, each in its own module."""

from __future__ import annotations

import argparse
import sys

from pacer_plus_core.cli import (
    bag_cmd,
    bench_cmd,
    demo_cmd,
    eval_cmd,
    humanoid_cmd,
    motion_cmd,
    plan_cmd,
    replay_cmd,
    sumo_cmd,
    train_cmd,
)

_COMMANDS = (demo_cmd, humanoid_cmd, motion_cmd, plan_cmd, train_cmd, eval_cmd, bench_cmd, bag_cmd, sumo_cmd,
             replay_cmd)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="pacer-plus",
        description="Physics-based pedestrian animation for driving simulators (MuJoCo, CPU).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in _COMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pacer-plus`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (ValueError, OSError) as exc:  # MotionError, TrajectoryError, bad parameters, missing files
        print(f"pacer-plus {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
