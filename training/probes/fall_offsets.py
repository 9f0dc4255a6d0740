"""Probe: where the body is against its reference in the 1.5 s before each fall (falls only).

Per case of a suite (repeat 0): the pelvis offset from the reference pelvis along and across the
reference's direction of travel (m; along < 0: behind) 45 / 30 / 15 / 5 frames before the fall, the
reference pelvis speed there, its largest speed drop over the 2 s before, and the body's speed 0.5 s
before. Reads whether falls follow a lag (the body not keeping up with a slowing or turning
reference) or an overshoot (not braking). Session 21.

    python training/probes/fall_offsets.py POLICY [standard|street|FILE]
"""
import os, sys, numpy as np
from pacer_plus_core import evaluation as ev
from pacer_plus_core.policy import Policy
from pacer_plus_core.motion.clip import forward_kinematics
pol = Policy(sys.argv[1])
suite = sys.argv[2] if len(sys.argv) > 2 else "standard"
for case in ev.load_suite(suite):
    terrain, traj, mask, res = ev.plan_case(case)
    ref = res.reference
    rp, _ = forward_kinematics(ref.local_rot, ref.root_pos)
    env, obs = ev.case_env(pol, terrain, mask, res, ref.num_frames - 1, "falls")
    body = [env.body_poses()[0][0][0]]
    end = None
    for f in range(1, ref.num_frames):
        r = env.step(pol(obs)); obs = r.obs
        if r.reason[0] != 0:
            end = f; break
        body.append(env.body_poses()[0][0][0])
    body = np.array(body)
    if end is None:
        print(f"{case.name:20s} up"); continue
    v = np.gradient(rp[:, 0, :2], axis=0) * 30
    sp = np.linalg.norm(v, axis=1)
    out = []
    for back in (45, 30, 15, 5):
        f = max(end - back, 0)
        w = slice(max(f - 8, 0), f + 1)
        d = v[w].mean(0); n = np.linalg.norm(d)
        e = body[f, :2] - rp[f, 0, :2]
        along = float(e @ d / n) if n > 0.1 else float("nan")
        side = float((d[0] * e[1] - d[1] * e[0]) / n) if n > 0.1 else float("nan")
        out.append(f"-{back}: along {along:+.2f} side {side:+.2f} refspd {sp[f]:.2f}")
    w = slice(max(end - 60, 0), end)
    drop = sp[w].max() - sp[max(end - 10, 0):end].min()
    bs = np.linalg.norm(np.gradient(body[:, :2], axis=0), axis=1) * 30
    print(f"{case.name:20s} fall {end:4d} | " + " | ".join(out) + f" | ref speed drop in 2 s {drop:.2f}, body speed at -15 {bs[end-15]:.2f}", flush=True)
