"""Can *any* controller keep the physics body on a reference? Predictive sampling around a policy.

At every control step each environment's state is copied into ``--samples`` rollout
environments; each rolls ``--horizon`` steps ahead with the policy's mean action plus a smooth
random perturbation (sample 0: none; sample 1: the previous step's best, shifted; half the rest
explore around that), scored by the environment's own reward with a penalty for any
termination (the suite's stops: a fall, a tracked body 0.3 m off, the root 0.5 m off the path).
The first action of the best rollout is applied. This is offline optimal control with the true
simulator (MuJoCo MPC's "predictive sampling"), far too slow for the runtime. It answers whether
a reference is trackable within the suite's bounds at all, and gives a policy-improvement
operator whose actions a policy can be trained to imitate (``--config``: collect them on a
training pool, never on the evaluation cases).

    # one standard-suite case (a diagnostic: nothing is trained on it)
    OMP_NUM_THREADS=1 python training/probes/mpc.py POLICY --case flat_walk_normal [--frames 601] \
        [--planner max_yaw_rate:1.5,path_smoothing:1.2]   # the case re-planned with other PlannerConfig fields
    # one corner of corner_matrix.py (90 degrees at 1.0 m/s)
    OMP_NUM_THREADS=1 python training/probes/mpc.py POLICY --case corner:90:1.0
    # labels on a training pool: --envs episodes side by side, for --seconds of wall time
    OMP_NUM_THREADS=1 python training/probes/mpc.py POLICY --config training/configs/gestures_mixed.yaml \
        --envs 8 --seconds 1800 --out runs/mpc/labels.npz
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from dataclasses import dataclass

import numpy as np
import torch

from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.rewards import Termination, TerminationConfig
from pacer_plus_core.evaluation import case_env, load_suite, plan_case
from pacer_plus_core.metrics import tracking
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.policy import Policy
from pacer_plus_core.training.config import load_config

MPPI_TEMPERATURE = 0.1
"""Return units of the MPPI-weighted label stored beside the best sample's action (not applied)."""
SHARED = ("envfail_count", "envvisit_count")  # pool-sized state, not per environment


@dataclass(frozen=True)
class MPCConfig:
    samples: int = 24
    horizon: int = 12
    sigma: float = 0.15
    knot: int = 3
    penalty: float = 20.0
    discount: float = 0.97
    vine: int = 0
    """> 0: each sample perturbs only its first ``vine`` steps by one constant offset and then follows
    the policy (rollout policy improvement: the label is the best first move *given the policy's
    own continuation*, TRPO's "vine" branching); 0: smooth open-loop plans carried over steps."""


def smooth_noise(rng, shape: tuple[int, ...], horizon: int, knot: int, sigma: float) -> np.ndarray:
    """Piecewise-linear random action perturbations ``shape + (horizon, 69)``."""
    knots = rng.normal(0.0, sigma, size=(*shape, horizon // knot + 2, 69))
    t = np.arange(horizon) / knot
    i = t.astype(int)
    w = (t - i)[:, None]
    return knots[..., i, :] * (1 - w) + knots[..., i + 1, :] * w


class Planner:
    """Predictive sampling for every environment of ``env`` with a rollout twin of M·N envs."""

    def __init__(self, env: PedestrianEnv, policy: Policy, cfg: MPCConfig, seed: int = 0) -> None:
        self.env, self.policy, self.cfg = env, policy, cfg
        m, n = env.num_envs, cfg.samples
        self.roll = PedestrianEnv(dataclasses.replace(env.config, num_envs=m * n), pool=env.pool, terrain=env.terrain)
        self.rng = np.random.default_rng(seed)
        self.prev = np.zeros((m, cfg.horizon, 69))
        self.picked_policy = 0
        self.decisions = 0

    def reset_plans(self, ids: np.ndarray) -> None:
        self.prev[ids] = 0.0

    def actions(self, obs: np.ndarray, limit: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(chosen actions, the policy's own actions) for the current states ``(M, 69)`` each.

        Args:
            limit: per environment, control steps left in its plan (rollouts stop there).
        """
        cfg, env, roll = self.cfg, self.env, self.roll
        m, n, h = env.num_envs, cfg.samples, cfg.horizon
        state = env.get_state()
        roll.set_state({k: v if k in SHARED else np.repeat(v, n, axis=0) for k, v in state.items()})
        roll.mask_switch[:] = np.iinfo(np.int64).max // 2  # masks stay as they are in the rollouts
        if cfg.vine > 0:
            eps = np.zeros((m, n, h, 69))
            eps[:, 1:, : cfg.vine] = self.rng.normal(0.0, cfg.sigma, size=(m, n - 1, 1, 69))
        else:
            eps = smooth_noise(self.rng, (m, n), h, cfg.knot, cfg.sigma)
            shifted = np.concatenate([self.prev[:, 1:], np.zeros((m, 1, 69))], axis=1)
            eps[:, 0] = 0.0
            eps[:, 1] = shifted
            eps[:, 2 : n // 2] += shifted[:, None]
        eps = eps.reshape(m * n, h, 69)
        ro = np.repeat(obs, n, axis=0)
        ret, alive = np.zeros(m * n), np.ones(m * n, dtype=bool)
        if limit is not None:
            left = np.repeat(limit, n)
        first = None
        for k in range(h):
            if limit is not None:
                alive &= left > k
                if not alive.any():
                    break
            a = self.policy(ro)
            if k == 0:
                first = a[::n].copy()
            r = roll.step(np.clip(a + eps[:, k], -1.0, 1.0))
            g = cfg.discount**k
            ret += alive * r.rewards["total"] * g
            ret[alive & r.terminated] -= cfg.penalty * g
            alive &= ~(r.terminated | r.truncated)
            ro = r.obs
        ret = ret.reshape(m, n)
        best = ret.argmax(axis=1)
        eps = eps.reshape(m, n, h, 69)
        w = np.exp((ret - ret.max(axis=1, keepdims=True)) / MPPI_TEMPERATURE)
        w /= w.sum(axis=1, keepdims=True)
        self.returns = ret  # (M, N): sample 0 is the policy's own continuation
        self.weighted = np.clip(first + np.einsum("mn,mna->ma", w, eps[:, :, 0]), -1.0, 1.0)
        self.prev = eps[np.arange(m), best]
        self.picked_policy += int((best == 0).sum())
        self.decisions += m
        return np.clip(first + self.prev[:, 0], -1.0, 1.0), first


def run_case(policy: Policy, case_name: str, cfg: MPCConfig, frames: int, planner_cfg=None) -> dict:
    """One standard case, ``SUITE:NAME`` of another shipped suite, or ``corner:ANGLE:SPEED``
    (``corner_matrix.corner_plan``); ``planner_cfg``: a ``PlannerConfig`` to re-plan a suite case with."""
    if case_name.startswith("corner:"):
        from corner_matrix import corner_plan

        _, angle, speed = case_name.split(":")
        terrain, mask, result, _ = corner_plan(float(angle), float(speed))
        traj = result.trajectory
    else:  # a standard case, or SUITE:NAME of another shipped suite (e.g. street:stand)
        suite, _, name = case_name.rpartition(":")
        case = next(c for c in load_suite(suite or "standard") if c.name == name)
        terrain, traj, mask, result = plan_case(case, planner_cfg)
    steps = min(result.reference.num_frames - 1, frames - 1)
    env, obs = case_env(policy, terrain, mask, result, steps, threads=1)
    planner = Planner(env, policy, cfg)
    pos_l, ended, t0 = [env.body_poses()[0][0]], None, time.perf_counter()
    for t in range(steps):
        action, _ = planner.actions(obs, limit=np.array([steps - t]))
        res = env.step(action)
        if res.reason[0] != 0:
            ended = Termination(int(res.reason[0])).name.lower()
            break
        obs = res.obs
        pos_l.append(env.body_poses()[0][0])
        if t % 60 == 0:
            print(f"t={t} {time.perf_counter() - t0:.0f}s", flush=True)
    pos = np.stack(pos_l)
    ref_pos, _ = forward_kinematics(result.reference.local_rot, result.reference.root_pos)
    k = len(pos)
    return {"case": case_name, "frames": k, "ended_by": ended, "success": ended is None and k >= steps + 1,
            "mpjpe_mm": tracking.mpjpe_mm(pos, ref_pos[:k], mask),
            "traj_error_m": tracking.trajectory_error_m(pos[:, 0, :2], traj.position(result.times[:k])),
            "picked_policy_share": planner.picked_policy / max(planner.decisions, 1),
            "seconds": round(time.perf_counter() - t0, 1), **dataclasses.asdict(cfg)}  # fmt: skip


def collect(policy: Policy, config: str, cfg: MPCConfig, envs: int, seconds: float, seed: int, out: str) -> dict:
    """Run the planner on a training pool's random starts; save (obs, chosen action, policy action)."""
    tc = load_config(config)
    # the suite's stops (0.3 m tracked bodies), so that the planner aims at what the suite asks
    ecfg = dataclasses.replace(tc.env, num_envs=envs, threads=1, seed=seed, **policy.env_overrides(),
                               termination=TerminationConfig(episode_steps=tc.env.termination.episode_steps))
    env = PedestrianEnv(ecfg)
    obs = env.reset()
    planner = Planner(env, policy, cfg, seed=seed)
    obs_l, act_l, pol_l, w_l, ret_l = [], [], [], [], []
    fails = steps = 0

    def save() -> None:  # every 50 steps and at the end, so that a stopped collection keeps its labels
        np.savez_compressed(out, obs=np.concatenate(obs_l), act=np.concatenate(act_l), pol=np.concatenate(pol_l),
                            act_w=np.concatenate(w_l), ret=np.concatenate(ret_l))

    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        limit = env.pool.starts[np.searchsorted(env.pool.starts, env.frame, side="right")] - env.frame - 1
        action, own = planner.actions(obs, limit=limit)
        obs_l.append(obs.astype(np.float32))
        act_l.append(action.astype(np.float32))
        pol_l.append(own.astype(np.float32))
        w_l.append(planner.weighted.astype(np.float32))
        ret_l.append(planner.returns.astype(np.float32))
        r = env.step(action)
        done = r.terminated | r.truncated
        fails += int(r.terminated.sum())
        steps += envs
        planner.reset_plans(np.flatnonzero(done))
        obs = r.obs
        if len(obs_l) % 50 == 0:
            save()
            print(f"{steps} labels, {fails} failures ({steps / max(fails, 1):.0f} steps per failure), "
                  f"{time.perf_counter() - t0:.0f}s", flush=True)  # fmt: skip
    save()
    return {"labels": steps, "failures": fails, "seconds": round(time.perf_counter() - t0, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("policy")
    ap.add_argument("--case", default=None)
    ap.add_argument("--config", default=None)
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--samples", type=int, default=24)
    ap.add_argument("--horizon", type=int, default=12)
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--knot", type=int, default=3)
    ap.add_argument("--penalty", type=float, default=20.0)
    ap.add_argument("--vine", type=int, default=0)
    ap.add_argument("--frames", type=int, default=601)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    ap.add_argument("--planner", default=None, help="re-plan a suite case: field:value,... (planner_variants.py)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = Policy(args.policy)
    cfg = MPCConfig(args.samples, args.horizon, args.sigma, args.knot, args.penalty, vine=args.vine)
    if args.config:
        print(json.dumps(collect(policy, args.config, cfg, args.envs, args.seconds, args.seed, args.out)))
    else:
        planner_cfg = None
        if args.planner:
            from planner_variants import parse

            from pacer_plus_core.planner.planner import PlannerConfig

            planner_cfg = dataclasses.replace(PlannerConfig(), **parse("v=" + args.planner)[1])
        out = run_case(policy, args.case or "flat_walk_normal", cfg, args.frames, planner_cfg)
        print(json.dumps({**out, "planner": args.planner}))


if __name__ == "__main__":
    main()
