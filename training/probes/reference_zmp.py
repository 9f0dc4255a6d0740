"""Is a planned reference dynamically plausible? Its zero-moment point against its support polygon.

For every frame of a case's planned reference: the body's centre of mass (the model's segment masses
at the reference pose), its acceleration (central differences, smoothed over 5 frames), the
cart-table zero-moment point ``zmp = com_xy - (com_z - ground) / (g + com_acc_z) * com_acc_xy`` (no
angular-momentum term), and the support polygon: the convex hull of the sole points within 2 cm of
the terrain. Reports per case the share of frames with feet down whose ZMP lies more than 3 / 5 cm
outside the hull and the largest excursion, and with ``--frames A:B`` the per-frame trace. A
physical body that tracks a reference whose ZMP leaves the support for long must deviate from it.
Session 19 found a planned stop whose standing pelvis sat 10-12 cm ahead of its feet this way.

    python training/probes/reference_zmp.py [--suite standard] [--cases a,b] [--frames A:B]
    python training/probes/reference_zmp.py --clips dm_walk,cmu_007_01_walk [--frames A:B]
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from pacer_plus_core.evaluation import load_suite, plan_case
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.motion.skeleton import default_skeleton, forward_kinematics, sole_positions

G = 9.81


def _outside(p: np.ndarray, pts: np.ndarray) -> float:
    """Distance (m) of point ``p`` outside the convex hull of ``pts`` (0 inside)."""
    if len(pts) < 3:
        return float(np.min(np.linalg.norm(pts - p, axis=1))) if len(pts) else np.nan
    try:
        hull = ConvexHull(pts)
    except Exception:  # collinear or repeated points: nearest point instead
        return float(np.min(np.linalg.norm(pts - p, axis=1)))
    eq = hull.equations  # a x + b y + c <= 0 inside
    if (eq[:, :2] @ p + eq[:, 2] <= 0).all():
        return 0.0
    best = np.inf
    v = pts[hull.vertices]
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        ab = b - a
        t = np.clip((p - a) @ ab / max(ab @ ab, 1e-12), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(a + t * ab - p)))
    return best


def clip_zmp(clip, height_fn) -> dict[str, np.ndarray]:
    """Per frame of a ``MotionClip`` (a planned reference or a library clip): ZMP outside the support."""
    from pacer_plus_core.motion import clip as mc

    model = build_humanoid(floor=True).model
    data = mujoco.MjData(model)
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    pos, grot = forward_kinematics(clip.local_rot, clip.root_pos)
    qpos = np.concatenate([clip.root_pos, grot[:, 0], np.clip(mc.hinge_angles(clip), lo, hi)], axis=1)
    n = len(qpos)
    com = np.empty((n, 3))
    for f in range(n):
        data.qpos[:] = qpos[f]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        com[f] = data.subtree_com[1]
    dt = 1.0 / clip.fps
    acc = np.zeros_like(com)
    acc[1:-1] = (com[2:] - 2 * com[1:-1] + com[:-2]) / dt**2
    k = np.ones(5) / 5
    acc = np.stack([np.convolve(np.pad(acc[:, i], 2, mode="edge"), k, mode="valid") for i in range(3)], 1)
    ground = height_fn(com[:, :2])
    zmp = com[:, :2] - ((com[:, 2] - ground) / (G + acc[:, 2]))[:, None] * acc[:, :2]
    soles = sole_positions(pos, grot)
    height = soles[..., 2] - height_fn(soles[..., :2])
    out = np.full(n, np.nan)
    for f in range(n):
        down = soles[f, height[f] < 0.02, :2]
        if len(down):
            out[f] = _outside(zmp[f], down)
    feet = default_skeleton().sole_foot
    planted = np.stack([(height[:, feet == i] < 0.02).any(axis=1) for i in (0, 1)], 1)
    return {"outside": out, "com": com, "zmp": zmp, "planted": planted}


def case_zmp(case) -> dict[str, np.ndarray]:
    """``clip_zmp`` of a suite case's planned reference."""
    terrain, _, _, result = plan_case(case)
    return clip_zmp(result.reference, terrain.height_at)


def _report(name: str, r: dict, frames: str) -> None:
    o = r["outside"]
    ok = ~np.isnan(o)
    print(f"{name:22s} frames {len(o)} feet down {ok.sum()} ZMP >3 cm out {np.mean(o[ok] > 0.03):.1%} "
          f">5 cm {np.mean(o[ok] > 0.05):.1%} max {np.nanmax(o) * 100:.1f} cm (frame {int(np.nanargmax(o))}); "
          f"airborne {int((~ok).sum())}")  # fmt: skip
    if frames:
        a, b = (int(x) for x in frames.split(":"))
        for f in range(a, min(b, len(o))):
            print(f"  {f} out {o[f] * 100:5.1f} cm  planted {r['planted'][f].astype(int)}  com {r['com'][f].round(3)}"
                  f"  zmp {r['zmp'][f].round(3)}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", default="standard")
    ap.add_argument("--cases", default="")
    ap.add_argument("--frames", default="")
    ap.add_argument("--clips", default="", help="library clips instead of suite cases (comma-separated)")
    args = ap.parse_args()
    names = set(filter(None, args.cases.split(",")))
    if args.clips:
        from pacer_plus_core.motion.library import shipped_library

        lib = shipped_library()
        flat = lambda xy: np.zeros(np.shape(xy)[:-1])  # noqa: E731
        for name in args.clips.split(","):
            clip = lib[name]
            lift = sole_positions(*forward_kinematics(clip.local_rot, clip.root_pos))[..., 2].min()
            clip = clip.replace(root_pos=clip.root_pos - np.array([0.0, 0.0, lift]))  # lowest sole on the ground
            _report(name, clip_zmp(clip, flat), args.frames)
        return
    for case in load_suite(args.suite):
        if names and case.name not in names:
            continue
        _report(case.name, case_zmp(case), args.frames)

if __name__ == "__main__":
    main()
