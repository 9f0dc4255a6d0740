"""Export the shippable policy (fp16 actor + normaliser) from a run's training checkpoint.

    .venv/bin/python training/export_policy.py runs/NAME training/lab/runs/NAME [--assist SCALE] [--assist-boost SCALE]

Writes ``policy.safetensors`` (no pickle, config and sample count in its metadata) and a copy of
the run's ``training_record.json`` into the destination folder. The weight average (``ema/``) is
exported when the run keeps one (``ppo.ema_decay``), as the trainer's own export does. The file
records the assist scale it runs with: the curriculum's at the checkpoint, or ``--assist`` (a
policy trained at a lower scale may be shipped with more help; the record keeps both), and
``--assist-boost`` its scale for a body about to fall (``EnvConfig.assist_boost``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from safetensors.torch import load_file

from pacer_plus_core.policy import save_policy


def main() -> None:
    parser = argparse.ArgumentParser(description="Export a run's shippable policy file and its record.")
    parser.add_argument("run", type=Path, help="the run directory (checkpoint.safetensors, checkpoint.json)")
    parser.add_argument("dest", type=Path, help="where policy.safetensors and training_record.json go")
    parser.add_argument("--assist", type=float, help="the assist scale the file runs with (default: as trained)")
    parser.add_argument("--assist-boost", type=float,
                        help="the assist's scale for a body about to fall (default: as trained)")
    args = parser.parse_args()
    run, dest, shipped = args.run, args.dest, args.assist
    tensors = load_file(str(run / "checkpoint.safetensors"))
    meta = json.loads((run / "checkpoint.json").read_text())
    prefix = "ema/" if any(k.startswith("ema/") for k in tensors) else "model/"
    model = {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
    trained = meta["progress"].get("assist", meta["config"]["env"].get("assist", 0.0))
    # the curriculum's assist at this checkpoint is what the policy runs with, unless --assist says otherwise
    meta["config"]["env"]["assist"] = trained if shipped is None else shipped
    trained_boost = meta["config"]["env"].get("assist_boost", 0.0)
    if args.assist_boost is not None:
        meta["config"]["env"]["assist_boost"] = args.assist_boost
    save_policy(model, meta["config"], meta["progress"]["samples"], dest / "policy.safetensors", meta["git_revision"])
    record = json.loads((run / "training_record.json").read_text())
    record["trained_assist"], record["shipped_assist"] = trained, meta["config"]["env"]["assist"]
    record["trained_assist_boost"] = trained_boost
    record["shipped_assist_boost"] = meta["config"]["env"].get("assist_boost", 0.0)
    (dest / "training_record.json").write_text(json.dumps(record, indent=1))
    size = (dest / "policy.safetensors").stat().st_size / 1e6
    print(f"exported {dest / 'policy.safetensors'} ({size:.1f} MB) at {meta['progress']['samples']} samples")


if __name__ == "__main__":
    main()
