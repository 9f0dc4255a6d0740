"""Distil a policy's symmetric part into one network: ``½ (π(o) + M π(M o))`` (``env/mirror.py``).

States come from rollouts on a training configuration's pool (never the suite), each round with the
network being fitted acting (DAgger), plus their mirror images; the labels are the symmetric part of
the *original* policy at every state, so the fitted actor is symmetric on the data by construction.
Only the actor's mean moves; normaliser and log std are kept. The last ``--val`` share of each
round's states is held out, and the log shows the held-out error and the fitted actor's own
symmetry gap.

    OMP_NUM_THREADS=1 python training/probes/symmetrize.py POLICY CONFIG.yaml --out OUT.safetensors \
        [--rounds 2] [--envs 32] [--steps 1000] [--epochs 15] [--noise 0.05]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from pacer_plus_core.env.mirror import mirror_observations, mirrored
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.policy import Policy, save_policy
from pacer_plus_core.training.config import load_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("policy")
    ap.add_argument("config")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--envs", type=int, default=32)
    ap.add_argument("--steps", type=int, default=1000, help="control steps per environment per round")
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--noise", type=float, default=0.05, help="action noise while collecting (wider states)")
    ap.add_argument("--val", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    teacher = Policy(args.policy)
    student = Policy(args.policy)
    model = student.model
    cfg = load_config(args.config, [f"env.num_envs={args.envs}", "env.threads=1", f"env.seed={args.seed + 100}",
                                    *(f"env.{k}={v}" for k, v in teacher.env_overrides().items())])  # fmt: skip
    env = PedestrianEnv(cfg.env)
    with_prior = teacher.with_prior

    def label(x: np.ndarray) -> np.ndarray:
        return 0.5 * (teacher(x) + mirrored(teacher, x, with_prior))

    def mean(x: torch.Tensor) -> torch.Tensor:
        return model.distribution(x).mean

    params = [p for n, p in model.named_parameters() if n.startswith(("actor", "actor_enc"))]
    opt = torch.optim.Adam(params, lr=args.lr)
    train_x, train_y, val_x, val_y = [], [], [], []
    for rnd in range(args.rounds):
        t0 = time.perf_counter()
        obs, states, falls = env.reset(), [], 0
        for _ in range(args.steps):
            states.append(obs.copy())
            act = student(obs) + args.noise * rng.normal(size=(len(obs), 69))
            r = env.step(act)
            falls += int(r.terminated.sum())
            obs = r.obs
        x = np.concatenate(states)
        k = int(len(x) * (1 - args.val))
        for part, xs, ys in ((slice(0, k), train_x, train_y), (slice(k, None), val_x, val_y)):
            xp = np.concatenate([x[part], mirror_observations(x[part], with_prior)]).astype(np.float32)
            xs.append(xp)
            ys.append(label(xp).astype(np.float32))
        xt, yt = torch.from_numpy(np.concatenate(train_x)), torch.from_numpy(np.concatenate(train_y))
        xv, yv = torch.from_numpy(np.concatenate(val_x)), torch.from_numpy(np.concatenate(val_y))

        ends = round(1000 * falls / x.shape[0], 1)

        def report(epoch: int, rnd=rnd, xt=xt, xv=xv, yv=yv, ends=ends, t0=t0) -> None:
            with torch.no_grad():
                err = float(((mean(xv) - yv) ** 2).mean())
                gap = float(((mean(xv) - mirrored(mean, xv, with_prior)) ** 2).mean())
            print(json.dumps({"round": rnd, "epoch": epoch, "states": len(xt), "val_err": round(err, 5),
                              "val_sym_gap": round(gap, 5), "ends_per_1000": ends,
                              "s": round(time.perf_counter() - t0)}), flush=True)  # fmt: skip

        report(0)
        for epoch in range(1, args.epochs + 1):
            perm = torch.randperm(len(xt))
            for start in range(0, len(xt), args.batch):
                idx = perm[start : start + args.batch]
                loss = ((mean(xt[idx]) - yt[idx]) ** 2).mean()
                opt.zero_grad()
                loss.backward()
                opt.step()
            if epoch % 5 == 0 or epoch == args.epochs:
                report(epoch)
    save_policy(model.state_dict(), teacher.config, teacher.samples, args.out)
    print(json.dumps({"out": args.out}))


if __name__ == "__main__":
    main()
