"""``pacer-plus bag repair``: make a crashed recording readable again."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bag`` subcommand."""
    p = sub.add_parser("bag", help="bag tools (repair a crashed recording)")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, metavar="ACTION")
    r = bag_sub.add_parser("repair", help="rebuild a readable bag from a crashed recording's flushed chunks")
    r.add_argument("broken", type=Path, help="the crashed bag directory (or its .mcap file)")
    r.add_argument("out", type=Path, help="the new bag directory (must not exist)")
    r.add_argument("--json", action="store_true", help="print JSON (bag, messages, seconds)")
    r.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Repair and report the messages recovered."""
    from rosbags.highlevel import AnyReader

    from pacer_plus_core.recording.bag import repair

    out = repair(args.broken, args.out)
    with AnyReader([out]) as reader:
        count, seconds = reader.message_count, reader.duration / 1e9
    if args.json:
        print(json.dumps({"bag": str(out), "messages": int(count), "seconds": round(seconds, 3)}))
    else:
        print(f"{out}: {count} messages recovered, {seconds:.2f} s")
    return 0
