"""Convert the shared mocap into the motion library that ships with the package.

    .venv/bin/python training/build_motion_library.py [--shared ../shared/motions] [--out DIR]

Reads DeepMimic clips and CMU iClone BVH files, retargets them onto the default body, resamples
to 30 fps, spreads single-frame jumps of the pelvis and spine over neighbouring frames in the
locomotion (``motion.clip.smooth_pops``; DeepMimic's walk has a mid-cycle seam), aligns them with
the ground, canonicalises them (start at the origin facing +x) and
writes ``pacer_plus_core/motion/data/library.npz`` plus ``PROVENANCE.md`` (one row per clip:
source file, licence, quality figures). Mirrored copies are not stored: ``clip.mirror`` makes them.
"""

from __future__ import annotations

import argparse
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.importers.bvh import load_bvh
from pacer_plus_core.motion.importers.deepmimic import load_deepmimic
from pacer_plus_core.motion.library import save_library

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "pacer_plus_core" / "motion" / "data"

MIT = "MIT (xbpeng/DeepMimic, (c) 2018 Xue Bin Peng); mocap from mocap.cs.cmu.edu / mocap.cs.sfu.ca"
ZLIB = "zlib (bullet3 / pybullet_data walker clips, PR #3076); mocap origin not stated"
CMU = ("CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu): free for research and commercial "
       "use, raw data not to be resold; iClone conversion")  # fmt: skip


@dataclass(frozen=True)
class Entry:
    """One clip to convert."""

    path: str
    name: str
    category: str
    labels: tuple[str, ...]
    licence: str
    reference: str = "first"  # BVH only: "first" or the file providing the T-pose


LOCO = "locomotion"
SKILL = "skill"
_T = "cmu_bvh/007_03.bvh"  # same rig, frame 0 is a T-pose

ENTRIES: tuple[Entry, ...] = (
    Entry("deepmimic/humanoid3d_walk.txt", "dm_walk", LOCO, ("walk", "walking at a normal pace", "stroll down the street"), MIT),
    Entry("deepmimic/humanoid3d_jog.txt", "dm_jog", LOCO, ("jog", "jogging", "light run"), MIT),
    Entry("deepmimic/humanoid3d_run.txt", "dm_run", LOCO, ("run", "running fast", "sprint"), MIT),
    Entry("deepmimic/humanoid3d_stealthy_walk.txt", "dm_stealthy_walk", LOCO, ("sneak", "stealthy walk", "tiptoe quietly"), MIT),
    Entry("deepmimic/humanoid3d_zombie_walk.txt", "dm_zombie_walk", LOCO, ("zombie walk", "shambling walk", "limp"), MIT),
    Entry("deepmimic/walker/0walk_forward.txt", "dm_walk_forward", LOCO, ("walk forward",), ZLIB),
    Entry("deepmimic/walker/turn_left0.txt", "dm_turn_left0", LOCO, ("walk turning left",), ZLIB),
    Entry("deepmimic/walker/turn_left1.txt", "dm_turn_left1", LOCO, ("walk turning left",), ZLIB),
    Entry("deepmimic/walker/turn_right0.txt", "dm_turn_right0", LOCO, ("walk turning right",), ZLIB),
    Entry("deepmimic/walker/turn_right1.txt", "dm_turn_right1", LOCO, ("walk turning right",), ZLIB),
    Entry("deepmimic/long/humanoid3d_long_walk1.txt", "dm_long_walk1", LOCO,
          ("long walk with turns and speed changes",), MIT),
    Entry("deepmimic/long/humanoid3d_long_walk2.txt", "dm_long_walk2", LOCO, ("long walk curving",), MIT),
    Entry("deepmimic/long/humanoid3d_long_walk3.txt", "dm_long_walk3", LOCO, ("long walk with turns",), MIT),
    Entry("deepmimic/long/humanoid3d_long_zombie.txt", "dm_long_zombie", LOCO, ("long zombie walk",), MIT),
    Entry("deepmimic/long/humanoid3d_stealthy_walk0.txt", "dm_stealthy_walk0", LOCO, ("long stealthy walk",), MIT),
    Entry("deepmimic/long/humanoid3d_stealthy_walk1.txt", "dm_stealthy_walk1", LOCO, ("long stealthy walk",), MIT),
    Entry("cmu_bvh/002_01.bvh", "cmu_002_01_walk", LOCO, ("walk",), CMU, _T),
    Entry("cmu_bvh/002_03.bvh", "cmu_002_03_jog", LOCO, ("run", "jog"), CMU, _T),
    Entry("cmu_bvh/005_01.bvh", "cmu_005_01_walk", LOCO, ("walk",), CMU, _T),
    Entry("cmu_bvh/006_01.bvh", "cmu_006_01_walk", LOCO, ("walk",), CMU, _T),
    Entry("cmu_bvh/007_01.bvh", "cmu_007_01_walk", LOCO, ("walk",), CMU, _T),
    Entry("cmu_bvh/007_02.bvh", "cmu_007_02_walk", LOCO, ("brisk walk",), CMU, _T),
    Entry("cmu_bvh/007_03.bvh", "cmu_007_03_walk", LOCO, ("walk",), CMU),
    Entry("cmu_bvh/007_05.bvh", "cmu_007_05_slow_walk", LOCO, ("slow walk", "walk slowly"), CMU),
    *(Entry(f"cmu_bvh/007_{k:02d}.bvh", f"cmu_007_{k:02d}_walk", LOCO, ("walk",), CMU) for k in range(6, 12)),
    Entry("cmu_bvh/002_05.bvh", "cmu_002_05_punch", SKILL, ("punch", "strike", "boxing"), CMU, _T),
    Entry("deepmimic/humanoid3d_punch.txt", "dm_punch", SKILL, ("punch",), MIT),
    Entry("deepmimic/humanoid3d_kick.txt", "dm_kick", SKILL, ("kick", "kick with the leg"), MIT),
    Entry("deepmimic/humanoid3d_jump.txt", "dm_jump", SKILL, ("jump", "hop in place"), MIT),
    Entry("deepmimic/humanoid3d_dance_a.txt", "dm_dance_a", SKILL, ("dance",), MIT),
    Entry("deepmimic/humanoid3d_dance_b.txt", "dm_dance_b", SKILL, ("dance",), MIT),
    Entry("deepmimic/humanoid3d_dance_spin.txt", "dm_dance_spin", SKILL, ("dance spin",), MIT),
    Entry("deepmimic/humanoid3d_spin.txt", "dm_spin", SKILL, ("spin",), MIT),
    Entry("deepmimic/humanoid3d_spinkick.txt", "dm_spinkick", SKILL, ("spin kick",), MIT),
    Entry("deepmimic/humanoid3d_cartwheel.txt", "dm_cartwheel", SKILL, ("cartwheel", "acrobatics"), MIT),
    Entry("deepmimic/humanoid3d_backflip.txt", "dm_backflip", SKILL, ("backflip",), MIT),
    Entry("deepmimic/humanoid3d_sideflip.txt", "dm_sideflip", SKILL, ("sideflip",), MIT),
    Entry("deepmimic/humanoid3d_crawl.txt", "dm_crawl", SKILL, ("crawl", "crawl on hands and knees"), MIT),
    Entry("deepmimic/humanoid3d_roll.txt", "dm_roll", SKILL, ("roll on the ground",), MIT),
    Entry("deepmimic/humanoid3d_getup_facedown.txt", "dm_getup_facedown", SKILL, ("get up from lying face down", "stand up from the ground"), MIT),
    Entry("deepmimic/humanoid3d_getup_faceup.txt", "dm_getup_faceup", SKILL, ("get up from lying on the back", "get up from the floor"), MIT),
)  # fmt: skip
_ON_THE_GROUND = {"dm_crawl", "dm_roll", "dm_getup_facedown", "dm_getup_faceup", "dm_cartwheel"}


def convert(entry: Entry, shared: Path) -> tuple[mc.MotionClip, str]:
    """Import, resample, ground-align and canonicalise one clip; returns it and the alignment used."""
    path = shared / entry.path
    if path.suffix == ".bvh":
        ref = entry.reference if entry.reference == "first" else str(shared / entry.reference)
        clip = load_bvh(path, reference=ref, name=entry.name)
    else:
        clip = load_deepmimic(path, name=entry.name)
    clip = mc.resample(clip, 30.0)
    if entry.category == LOCO:
        clip = mc.smooth_pops(clip)
    if entry.name in _ON_THE_GROUND:
        clip, how = mc.ground_align(clip, body_radius=0.05), "constant (whole body)"
    else:
        aligned = mc.ground_align(clip)
        how = "constant"
        q = mc.quality(aligned)
        walking = entry.category == LOCO and q["mean_root_speed_mps"] < 2.0  # runs have flight phases
        if walking and abs(q["median_lowest_foot_m"]) > 0.01:
            # the source floor drifts or its root height is missing ("Centered" CMU files)
            aligned, how = mc.ground_align(clip, per_frame=True, smooth_s=0.5), "per frame (0.5 s)"
        clip = aligned
    clip = mc.canonicalize(clip)
    rel = entry.path
    return clip.replace(labels=entry.labels, category=entry.category, licence=entry.licence,
                        source=f"shared/motions/{rel}"), how  # fmt: skip


def provenance(rows: list[tuple[mc.MotionClip, str, dict]], minutes: float, seconds: float) -> str:
    """The PROVENANCE.md text."""
    lines = [
        "# Motion library provenance",
        "",
        "Generated by `training/build_motion_library.py` from the mocap in the team's shared folder",
        f"(`shared/motions/`), in {seconds:.0f} s. Clips are retargeted onto the default body (1.72 m),",
        "resampled to 30 fps, single-frame pelvis/spine jumps of the locomotion spread over 8 frames",
        "(`motion.clip.smooth_pops`), ground-aligned and canonicalised. Quality columns: mean root speed (m/s),",
        "median lowest sole point (m), foot skating FS (mm/frame, sole points below 2 cm in two adjacent",
        "frames, UHC-style), penetration (mm). `src speed` is DeepMimic's root path length over",
        "duration on the source skeleton (before the leg-length scaling).",
        "",
        f"**Locomotion: {minutes:.2f} minutes** ({sum(1 for c, _, _ in rows if c.category == LOCO)} clips);",
        "mirrored copies (`motion.clip.mirror`) double it. The shared data has no clip that starts from",
        "or stops to standing; standing idle comes from the authored `stand_idle` gesture.",
        "",
        "Licences: DeepMimic clips MIT (LICENSE_DeepMimic_MIT.txt beside this file); pybullet walker clips",
        "zlib; CMU clips: free for research and commercial use, the raw data may not be resold (we ship",
        "only converted joint rotations).",
        "",
        "| clip | category | frames | s | speed | src speed | low foot | FS | pen | ground align | source | licence |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for clip, how, q in rows:
        src_speed = clip.meta.get("source_root_speed_mps", "")
        lic = clip.licence.split(" (")[0].split(":")[0]
        lines.append(
            f"| {clip.name} | {clip.category} | {q['frames']} | {q['duration_s']:.1f} | {q['mean_root_speed_mps']:.2f} "
            f"| {src_speed} | {q['median_lowest_foot_m']:.3f} | {q['foot_skating']:.1f} | {q['penetration_mm']:.1f} "
            f"| {how} | {clip.source} | {lic} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=REPO.parent / "shared" / "motions")
    parser.add_argument("--out", type=Path, default=DATA)
    args = parser.parse_args()
    t0 = time.perf_counter()
    rows = []
    for entry in ENTRIES:
        clip, how = convert(entry, args.shared)
        rows.append((clip, how, mc.quality(clip)))
        print(f"{clip.name:24s} {rows[-1][2]}  [{how}]")
    clips = [c for c, _, _ in rows]
    save_library(clips, args.out / "library.npz")
    minutes = sum(c.duration for c in clips if c.category == LOCO) / 60.0
    (args.out / "PROVENANCE.md").write_text(provenance(rows, minutes, time.perf_counter() - t0))
    shutil.copy(args.shared / "deepmimic" / "LICENSE_DeepMimic_MIT.txt", args.out / "LICENSE_DeepMimic_MIT.txt")
    size = (args.out / "library.npz").stat().st_size / 1e6
    print(f"wrote {args.out / 'library.npz'} ({len(clips)} clips, {size:.1f} MB); locomotion {minutes:.2f} min")


if __name__ == "__main__":
    main()
