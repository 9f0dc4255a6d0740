"""Fit a policy's actor to the planner's chosen actions (``mpc.py --config`` labels): one step of
expert iteration by supervised regression.

The observation normaliser and the log std are kept; only the actor's mean moves. The last
``--val`` share of each label file (later in time, so other episodes) is held out; the log shows
the held-out error of the policy as it was (its own actions against the labels) and after each
epoch, so a fit that learns the noise of the search rather than its signal is visible.

    OMP_NUM_THREADS=2 python training/probes/distill.py POLICY LABELS.npz... --out OUT.safetensors \
        [--epochs 20] [--lr 1e-4] [--val 0.15]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from pacer_plus_core.policy import Policy, save_policy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("policy")
    ap.add_argument("labels", nargs="+")
    ap.add_argument("--out", required=True)
    ap.add_argument("--epochs", type=int, default=20)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--val", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--label", default="act", choices=("act", "act_w"),
                    help="the applied (best-sample) action, or the MPPI-weighted one where stored")
    ap.add_argument("--critical", type=float, default=None,
                    help="only states where the best rollout beat the policy's own continuation by more than "
                         "this return keep the search's label; the rest are labelled with the policy's own action "
                         "(needs the stored returns)")
    args = ap.parse_args()
    torch.manual_seed(args.seed)
    policy = Policy(args.policy)
    model = policy.model
    tr, va = [], []
    for f in args.labels:
        d = np.load(f)
        k = int(len(d["obs"]) * (1 - args.val))
        y = d[args.label] if args.label in d else d["act"]
        if args.critical is not None:
            gap = d["ret"].max(axis=1) - d["ret"][:, 0]
            keep = gap > args.critical
            y = np.where(keep[:, None], y, d["pol"])
            print(json.dumps({"file": f, "critical_share": float(keep.mean()), "gap_p50_p90_p99":
                              np.percentile(gap, [50, 90, 99]).round(3).tolist()}))
        tr.append((d["obs"][:k], y[:k], d["pol"][:k]))
        va.append((d["obs"][k:], y[k:], d["pol"][k:]))
    xt, yt = (torch.from_numpy(np.concatenate([t[i] for t in tr])) for i in (0, 1))
    xv, yv, pv = (torch.from_numpy(np.concatenate([t[i] for t in va])) for i in (0, 1, 2))
    params = [p for n, p in model.named_parameters() if n.startswith(("actor", "actor_enc"))]
    opt = torch.optim.Adam(params, lr=args.lr)

    def mean(x):
        return model.distribution(x).mean

    with torch.no_grad():
        base = float(((pv - yv) ** 2).mean())
        start = float(((mean(xv) - yv) ** 2).mean())
    print(json.dumps({"train": len(xt), "val": len(xv), "val_mse_policy_actions": base, "val_mse_start": start}))
    best, best_state = start, {k: v.clone() for k, v in model.state_dict().items()}
    for epoch in range(args.epochs):
        perm = torch.randperm(len(xt))
        total = 0.0
        for i in range(0, len(xt), args.batch):
            idx = perm[i : i + args.batch]
            loss = ((mean(xt[idx]) - yt[idx]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(idx)
        with torch.no_grad():
            v = float(((mean(xv) - yv) ** 2).mean())
        print(json.dumps({"epoch": epoch + 1, "train_mse": total / len(xt), "val_mse": v}), flush=True)
        if v < best:
            best, best_state = v, {k: t.clone() for k, t in model.state_dict().items()}
    model.load_state_dict(best_state)
    save_policy(model.state_dict(), policy.config, policy.samples, args.out)
    print(json.dumps({"out": args.out, "val_mse_best": best, "val_mse_policy_actions": base}))


if __name__ == "__main__":
    main()
