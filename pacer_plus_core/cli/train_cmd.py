"""``pacer-plus train``: train the pedestrian policy (PPO + AMP), resumable."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from pacer_plus_core.cli.args import integer


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``train`` subcommand."""
    p = sub.add_parser("train", help="train the pedestrian policy (PPO + AMP, resumable)",
                       description="Train with a preset (cpu, paper) or a YAML file; checkpoints every few minutes "
                       "and on SIGINT/SIGTERM into --out; --resume continues the same run.")  # fmt: skip
    p.add_argument("--config", default="cpu", help="cpu, paper, or a YAML file (default cpu)")
    p.add_argument("--out", type=Path, help="run directory (checkpoints, TensorBoard logs, record)")
    p.add_argument("--resume", type=Path, help="continue the run in this directory")
    p.add_argument("--init", type=Path, metavar="RUN_DIR|POLICY",
                   help="new run warm-started from another run's checkpoint (networks and assist level, unless "
                   "the YAML config or --set names env.assist; "
                   "fresh optimiser and counters) or from a policy file (.safetensors: the actor; the critic "
                   "starts fresh and trains alone for ppo.critic_warmup iterations)")
    p.add_argument("--max-samples", type=integer(1), help="stop after this many environment steps in total")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a setting, e.g. --set ppo.lr=1e-4 --set env.num_envs=32")
    p.add_argument("--export", type=Path, help="also write the fp16 policy file here at the end")
    p.add_argument("--export-only", action="store_true",
                   help="with --resume DIR and --export FILE: write the policy file of DIR's checkpoint and exit "
                   "(no training; checkpoint.json and checkpoint.safetensors are enough)")
    p.add_argument("--export-raw", action="store_true",
                   help="with --export-only: write the current weights, not the run's weight average "
                   "(ppo.ema_decay)")
    p.add_argument("--json", action="store_true", help="print the JSON summary")
    p.set_defaults(run=run)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Train and print the summary."""
    # OpenMP workers must not spin while MuJoCo's threads step (shared/reference/perf-probe.md)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    from pacer_plus_core.training import config as tc
    from pacer_plus_core.training.runner import Trainer

    if args.export_only:
        from pacer_plus_core.training.checkpoint import export_checkpoint

        if args.resume is None or args.export is None:
            raise ValueError("--export-only needs --resume DIR and --export FILE")
        path = export_checkpoint(args.resume, args.export, raw=args.export_raw)
        print(json.dumps({"policy": str(path)}) if args.json else f"policy {path}")
        return 0
    if args.resume is None and args.out is None:
        raise ValueError("give --out DIR for a new run or --resume DIR to continue one")
    out = args.resume or args.out
    if args.resume is not None:
        meta = args.resume / "checkpoint.json"
        if not meta.is_file():
            raise ValueError(f"{args.resume}: no checkpoint to resume")
        saved = json.loads(meta.read_text())
        saved["config"] = tc.with_recorded_physics(saved["config"])
        cfg = tc.load_config(saved["config"]["name"])
        for key, value in tc.without_retired(_flatten_overrides(saved["config"])):
            cfg = tc.override(cfg, key, value)
        cfg = tc.apply_overrides(cfg, args.set)
    else:
        cfg = tc.load_config(args.config, args.set)
    trainer = Trainer(cfg, out)
    if args.resume is not None:
        trainer.resume()
    elif args.init is not None:
        # a warm start takes the source's assist unless the config or --set names one
        trainer.init_from(args.init, keep_assist="env.assist" in tc.named_keys(args.config, args.set))
    # progress lines on standard error, so that with --json standard output is one JSON document
    summary = trainer.train(args.max_samples, progress_print=lambda line: print(line, file=sys.stderr, flush=True))
    if args.export:
        summary["policy"] = str(trainer.export_policy(args.export))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{summary['samples']} samples at {summary['samples_per_s']}/s; checkpoint {summary['checkpoint']}")
    return 0


def _flatten_overrides(config: dict, prefix: str = "") -> list[tuple[str, object]]:
    """The saved config as ``(dotted key, value)`` pairs (JSON values, applied without parsing)."""
    out: list[tuple[str, object]] = []
    for k, v in config.items():
        if k == "name" and not prefix:
            continue
        if isinstance(v, dict):
            out += _flatten_overrides(v, f"{prefix}{k}.")
        elif isinstance(v, list):
            out.append((f"{prefix}{k}", tuple(tuple(x) if isinstance(x, list) else x for x in v)))
        else:
            out.append((f"{prefix}{k}", v))
    return out
