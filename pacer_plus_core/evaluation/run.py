"""Running evaluation cases: plan, roll out (a policy in MuJoCo, or the planner itself), score, aggregate."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.env import control
from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.env.rewards import Termination
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.evaluation.suite import PARTS, Case
from pacer_plus_core.metrics import distribution, tracking
from pacer_plus_core.metrics import foot as foot_metrics
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.io import resolve_content
from pacer_plus_core.motion.library import library_clips
from pacer_plus_core.motion.skeleton import forward_kinematics, sole_positions
from pacer_plus_core.planner import PlannerConfig, plan
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import SamplerConfig, Trajectory, sample_trajectory_on


def _trajectory(case: Case, terrain) -> Trajectory:
    """The case's path; it must stay on the terrain (beyond the border there is no ground).

    A seeded path that would leave it is drawn again from the same generator (paths that fit are
    the ones earlier versions drew); waypoints that leave it are an error of the case.
    """
    if case.waypoints is not None:
        traj = Trajectory.from_waypoints(np.array(case.waypoints), speed=case.speed)
        if not terrain.contains(traj.points).all():
            raise ValueError(f"case {case.name!r}: waypoints leave the {terrain.size[0]:g} m terrain")
        return traj
    rng = np.random.default_rng(case.trajectory_seed or 0)
    lo = max(0.3, case.speed - 0.3)
    cfg = SamplerConfig(duration=case.duration, speed_range=(lo, case.speed + 0.3), stop_rate=0.0)
    return sample_trajectory_on(rng, terrain, cfg)


def _mask(case: Case) -> np.ndarray:
    if case.joints is not None:
        m = np.zeros(cv.NUM_BODIES, dtype=bool)
        m[list(cv.bodies_from_names(case.joints))] = True
        return m
    if case.part == "confidence":  # video-style: a random fifth of the bodies unseen
        rng = np.random.default_rng(case.confidence_seed or 0)
        return rng.random(cv.NUM_BODIES) > 0.2
    return np.array(cv.body_part_mask(case.part))


def _content(case: Case):
    if case.content is None:
        return None, None
    return resolve_content(case.content)


def _metrics(pos, rot, ref_pos, root_xy, target_xy, mask, alive, fps, soles_rel) -> dict:
    out = {"traj_error_m": tracking.trajectory_error_m(root_xy, target_xy),
           "fs_mm": foot_metrics.foot_skate_mm(soles_rel), "fl_mm": foot_metrics.floating_mm(soles_rel),
           "penetration_mm": foot_metrics.penetration_mm(soles_rel),
           "vel_err": tracking.velocity_error_mm(pos, ref_pos, mask),
           "acc_err": tracking.acceleration_error_mm(pos, ref_pos, mask),
           "jitter": tracking.jitter(pos, fps), "mpjpe_mm": {}, "gmpjpe_mm": {}}  # fmt: skip
    for part in PARTS:
        m = mask & np.array(cv.body_part_mask(part))
        out["mpjpe_mm"][part] = tracking.mpjpe_mm(pos, ref_pos, m) if m.any() else None
        out["gmpjpe_mm"][part] = tracking.mpjpe_mm(pos, ref_pos, m, root_relative=False) if m.any() else None
    out["success"] = bool(alive and tracking.tracking_success(pos, ref_pos, mask))
    return out


def plan_case(case: Case, planner=None):
    """The case's terrain, trajectory, tracked-body mask and planned reference (``planner.plan``'s result).

    ``planner``: a ``planner.PlannerConfig`` to plan with instead of the defaults (probes of planner
    settings; the suite itself always plans with the defaults).
    """
    terrain = make_terrain(case.terrain, seed=case.terrain_seed)
    traj = _trajectory(case, terrain)
    clip, default_part = _content(case)
    mask = _mask(case)
    part = default_part or (case.part if case.part != "confidence" else "whole")
    result = plan(traj, content=clip, part=part, content_start=float(traj.times[0]) + case.start,
                  height_fn=terrain, duration=case.duration, config=planner or PlannerConfig())  # fmt: skip
    return terrain, traj, mask, result


STOPS = ("suite", "falls")
"""``run_case`` stop rules: the suite's (a fall, a tracked body 0.3 m from the reference, the root
0.5 m from the path: the environment's default ``TerminationConfig``) or falls only, a diagnostic
that shows how long a policy stays up when tracking errors do not end the case."""


REPEAT_HINGE_VEL_STD = 0.01
"""rad/s: the start's hinge-velocity perturbation of a repeat (``run_case(repeat=k)``, k > 0)."""


def case_env(policy, terrain, mask: np.ndarray, result, steps: int, stops: str = "suite", **env_fields):
    """One pedestrian on a planned case (``plan_case``), reset at its first frame: ``(env, obs)``.

    The case's mask is tracked throughout (no random masks), the episode lasts ``steps`` control
    steps, ``stops`` as in ``run_case``; ``env_fields`` are further ``EnvConfig`` fields.
    """
    cfg = EnvConfig(num_envs=1, masks=MaskSampler(probs=(("none", 1.0),), switch_range=(1e6, 1e6 + 1)),
                    **policy.env_overrides(), **env_fields)  # fmt: skip
    term = dataclasses.replace(cfg.termination, episode_steps=steps + 1)
    if stops == "falls":
        term = dataclasses.replace(term, max_joint_error=float("inf"), max_traj_error=float("inf"))
    env = PedestrianEnv(dataclasses.replace(cfg, termination=term), pool=pool_from_plans([result]), terrain=terrain)
    env.mask[:] = mask
    obs = env.reset(frames=np.array([0]))
    env.mask[:] = mask
    return env, obs


def run_case(case: Case, policy=None, stops: str = "suite", repeat: int = 0, planner=None) -> dict:
    """Plan the case and score it: the policy in MuJoCo, or the kinematic planner when None.

    Args:
        stops: ``suite`` (the standard rules) or ``falls`` (tracking and trajectory bounds off;
            success is then no fall plus PHC's rule, mean tracked error <= 0.5 m in every frame).
        repeat: 0 is the case itself; k > 0 starts the policy's rollout with every hinge velocity
            perturbed by ``REPEAT_HINGE_VEL_STD`` (seed k), physically nothing, but a 20 s rollout
            is chaotic (a 1e-6 change of the weights moves a case's fall by tens of frames), so
            repeats show the spread behind a single rollout's number.
        planner: planner settings for the case's reference (``plan_case``; None: the defaults).
    """
    if stops not in STOPS:
        raise ValueError(f"stops must be one of {', '.join(STOPS)}, got {stops!r}")

    terrain, traj, mask, result = plan_case(case, planner)
    ref = result.reference
    ref_pos, ref_rot = forward_kinematics(ref.local_rot, ref.root_pos)
    fps = ref.fps
    ended = None  # why a policy rollout stopped before the case's end (fall, tracking, trajectory)
    if policy is None:
        pos, rot, alive = ref_pos, ref_rot, True
        assist = assist_figures(np.zeros(1), 1.0)
    else:
        steps = ref.num_frames - 1
        env, obs = case_env(policy, terrain, mask, result, steps, stops)
        if repeat:
            env.perturb_velocities(REPEAT_HINGE_VEL_STD, np.random.default_rng(repeat))
        pos0, rot0 = env.body_poses()
        pos_l, rot_l, alive = [pos0[0]], [rot0[0]], True
        assist_l, torque_l = [0.0], [0.0]
        for _ in range(steps):
            r = env.step(policy(obs))
            assist_l.append(float(env.assist_force[0]))
            torque_l.append(float(env.assist_torque[0]))
            if r.reason[0] != 0:
                alive = False
                ended = Termination(int(r.reason[0])).name.lower()
                break
            obs = r.obs
            pos, quat = env.body_poses()
            pos_l.append(pos[0])
            rot_l.append(quat[0])
        pos, rot = np.stack(pos_l), np.stack(rot_l)
        assist = assist_figures(np.array(assist_l), env.weight, np.array(torque_l))
    n = len(pos)
    soles = sole_positions(pos, rot)
    soles[..., 2] -= terrain.height_at(soles[..., :2])
    metrics = _metrics(pos, rot, ref_pos[:n], pos[:, 0, :2], traj.position(result.times[:n]), mask, alive, fps,
                       soles)  # fmt: skip
    joint_err = np.linalg.norm(pos - ref_pos[:n], axis=-1).mean(axis=0) * 1000.0
    return {"case": case.name, "frames": n, "frames_planned": ref.num_frames, **metrics,
            **assist, "ended_by": ended,
            "joint_error_mm": dict(zip(cv.BODY_NAMES, joint_err.round(2).tolist(), strict=True)),
            "_series": {"root_xy": pos[:, 0, :2], "target_xy": traj.position(result.times[:n]), "pos": pos,
                        "fps": fps}}  # fmt: skip


ASSIST_KEYS = control.ASSIST_KEYS
"""The assist's disclosed figures in every row and aggregate (``assist_figures``)."""


def assist_figures(force: np.ndarray, weight: float, torque: np.ndarray | None = None) -> dict[str, float]:
    """The assist over a rollout, disclosed: ``control.AssistTally`` of its frames.

    Args:
        force: ``(T,)`` assist force norm per frame (N).
        weight: body weight (N).
        torque: ``(T,)`` assist torque norm per frame (N·m).
    """
    tally = control.AssistTally()
    tally.add(force, weight, torque)
    return tally.figures()


@functools.cache
def reference_features(segment_s: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and geometric features of the shipped locomotion (and mirrors), 10 s segments."""
    kin, geo = [], []
    for c in library_clips("locomotion"):
        for clip in (c, mc.mirror(c)):
            pos, _ = mc.fk(clip)
            n = int(segment_s * clip.fps)
            for a in range(0, max(len(pos) - n, 0) + 1, n):
                seg = pos[a : a + n]
                if len(seg) >= 60:
                    kin.append(distribution.kinetic_features(seg, clip.fps))
                    geo.append(distribution.geometric_features(seg, clip.fps))
    return np.array(kin), np.array(geo)


def distribution_metrics(rows: list[dict]) -> dict[str, float | None]:
    """FID_k, FID_g against the motion library, and diversity of the generated motion (kinetic)."""
    gen_k, gen_g = [], []
    for r in rows:
        s = r.get("_series")
        if s is None or len(s["pos"]) < 60:
            continue
        gen_k.append(distribution.kinetic_features(s["pos"], s["fps"]))
        gen_g.append(distribution.geometric_features(s["pos"], s["fps"]))
    if len(gen_k) < 2:
        return {"fid_k": None, "fid_g": None, "diversity": None}
    ref_k, ref_g = reference_features()
    gk, rk = distribution.normalise(np.array(gen_k), ref_k)
    gg, rg = distribution.normalise(np.array(gen_g), ref_g)
    return {"fid_k": distribution.fid(gk, rk), "fid_g": distribution.fid(gg, rg),
            "diversity": distribution.diversity(gk)}


def aggregate(rows: list[dict]) -> dict:
    """Suite-level figures: success rate and means over cases (per part where defined)."""

    def mean(key, part=None):
        vals = [r[key][part] if part else r[key] for r in rows]
        vals = [v for v in vals if v is not None and np.isfinite(v)]
        return float(np.mean(vals)) if vals else None

    errors = [r for r in rows if "error" in r]
    rows = [r for r in rows if "error" not in r]
    agg = {"success_rate": float(np.mean([r["success"] for r in rows])) if rows else None, "cases": len(rows),
           "errors": len(errors),
           "frames_mean": float(np.mean([r["frames"] for r in rows])) if rows else None}  # fmt: skip
    for k in ("traj_error_m", "fs_mm", "fl_mm", "penetration_mm", "vel_err", "acc_err", "jitter", *ASSIST_KEYS):
        agg[k] = mean(k)
    for k in ("mpjpe_mm", "gmpjpe_mm"):
        agg[k] = {p: mean(k, p) for p in PARTS}
    agg.update(distribution_metrics(rows))
    return agg


def run_suite(cases: list[Case], policy=None, stops: str = "suite", repeats: int = 1) -> dict:
    """Every case's metrics (``cases``) and the aggregate (``aggregate``); ``stops`` as in ``run_case``.

    With ``repeats`` > 1 (a policy only) each case runs that many times (``run_case(repeat=k)``),
    each row carries its ``repeat``, and the aggregate is over all rows.
    """
    if repeats < 1 or (repeats > 1 and policy is None):
        raise ValueError("repeats must be >= 1, and > 1 only with a policy (the planner is deterministic)")
    rows = []
    for c in cases:
        for k in range(repeats):
            try:
                row = run_case(c, policy, stops, repeat=k)
            except (ValueError, OSError) as exc:  # a bad case is reported, the others still run
                row = {"case": c.name, "error": str(exc)}
            rows.append(row | ({"repeat": k} if repeats > 1 else {}))
            if "error" in row:
                break
    report = {"cases": rows, "aggregate": aggregate(rows),
              "policy": "kinematic planner (no policy)" if policy is None else f"{policy.samples} samples",
              "stops": stops, "assist": None if policy is None else float(policy.assist),
              "assist_boost": None if policy is None else policy.assist_boost,
              "physics": dataclasses.asdict(policy.physics) if hasattr(policy, "physics") else None}  # fmt: skip
    return report
