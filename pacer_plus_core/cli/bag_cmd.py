"""``pacer-plus bag repair``: make a crashed recording readable again."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bag`` subcommand."""
    p = sub.add_parser("bag", help="bag tools (repair a crashed recording)")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, metavar="ACTION")
    r = bag_sub.add_parser("repair", help="rebuild a readable bag from a crashed recording's flushed chunks")
    r.add_argument("broken", type=Path, help="the crashed bag directory (or its .mcap file)")
    r.add_argument("out", type=Path, help="the new bag directory (must not exist)")
    r.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Repair and report the messages recovered."""
    from rosbags.highlevel import AnyReader

    from pacer_plus_core.recording.bag import repair

    out = repair(args.broken, args.out)
    with AnyReader([out]) as reader:
        print(f"{out}: {reader.message_count} messages recovered, {reader.duration / 1e9:.2f} s")
    return 0
