"""``pacer-plus motion``: list the library, import motion files, pick content from text."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pacer_plus_core.cli.args import number
from pacer_plus_core.motion.io import MotionFormat


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``motion list|import|from-text``."""
    p = sub.add_parser("motion", help="motion library, importers and text-to-content",
                       description="Inspect the shipped motion library, import motion files onto the pedestrian "
                       "skeleton, or choose motion content from a sentence.")  # fmt: skip
    msub = p.add_subparsers(dest="motion_command", required=True, metavar="ACTION")

    lst = msub.add_parser("list", help="list shipped clips (mocap and authored gestures)")
    lst.add_argument("--category", choices=["locomotion", "skill", "gesture"], help="only this category")
    lst.add_argument("--json", action="store_true", help="print JSON")
    lst.set_defaults(run=_list)

    imp = msub.add_parser("import", help="import a BVH / DeepMimic / SMPL .npz file and report its quality")
    imp.add_argument("file", type=Path)
    imp.add_argument("--format", default="auto", choices=[f.value for f in MotionFormat],
                     help="file format (default: from the extension and contents)")
    imp.add_argument("--out", type=Path, help="save the converted clip (pacer_plus .npz)")
    imp.add_argument("--fps", type=number(1.0, 1000.0), default=30.0, help="output frame rate (default 30)")
    imp.add_argument("--up", choices=["z", "y"], default="z", help="world up axis of SMPL .npz data (default z)")
    imp.add_argument("--confidence-threshold", type=number(0.0, 1.0), default=0.5,
                     help="video-derived SMPL: joints below this confidence get mask 0 (default 0.5)")
    imp.add_argument("--bvh-reference", default="first",
                     help="BVH reference posture: first (frame 0 is a T-pose), rest, or a BVH file of the same rig")
    imp.add_argument("--json", action="store_true", help="print JSON")
    imp.set_defaults(run=_import)  # fmt: skip

    txt = msub.add_parser("from-text", help="choose a clip and body-part mask for a sentence")
    txt.add_argument("prompt", help='e.g. "talk on the phone with the left hand"')
    txt.add_argument("--json", action="store_true", help="print JSON")
    txt.set_defaults(run=_from_text)


def _list(args: argparse.Namespace) -> int:
    from pacer_plus_core.motion.library import library_clips

    rows = [
        {"name": c.name, "category": c.category, "frames": c.num_frames, "duration_s": round(c.duration, 3),
         "labels": list(c.labels), "licence": c.licence, "source": c.source}
        for c in library_clips(args.category)
    ]  # fmt: skip
    if args.json:
        print(json.dumps({"clips": rows, "count": len(rows)}, indent=2))
    else:
        for r in rows:
            label = r["labels"][0] if r["labels"] else ""
            print(f"{r['name']:24s} {r['category']:10s} {r['duration_s']:6.1f} s  {label}")
        print(f"{len(rows)} clips")
    return 0


def _import(args: argparse.Namespace) -> int:
    from pacer_plus_core.motion import clip as mc
    from pacer_plus_core.motion.io import load_motion_file
    from pacer_plus_core.motion.library import save_library

    clip = load_motion_file(
        args.file, args.format, fps=args.fps, up=args.up,
        confidence_threshold=args.confidence_threshold, bvh_reference=args.bvh_reference,
    )  # fmt: skip
    report = {"file": str(args.file), "name": clip.name, **mc.quality(clip), **clip.meta}
    if clip.mask is not None:
        report["masked_fraction"] = round(float(clip.mask.mean()), 4)
    if args.out:
        report["out"] = str(save_library([clip], args.out))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(", ".join(f"{k}={v}" for k, v in report.items()))
    return 0


def _from_text(args: argparse.Namespace) -> int:
    from pacer_plus_core.motion.text import content_from_text

    content = content_from_text(args.prompt)
    report = {"prompt": content.prompt, "clip": content.clip.name, "score": round(content.score, 4),
              "label": content.label, "part": content.part.value, "joints": content.joints,
              "start_s": content.start, "duration_s": round(content.duration, 3)}  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{report['clip']} (score {report['score']}, '{report['label']}'), part {report['part']}: "
              f"{', '.join(report['joints'])}")  # fmt: skip
    return 0
