"""Export the shippable policy (fp16 actor + normaliser) from a run's training checkpoint.

    .venv/bin/python training/export_policy.py runs/NAME training/runs/NAME

Writes ``policy.safetensors`` (no pickle, config and sample count in its metadata) and a copy of
the run's ``training_record.json`` into the destination folder. The weight average (``ema/``) is
exported when the run keeps one (``ppo.ema_decay``), as the trainer's own export does.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from safetensors.torch import load_file

from pacer_plus_core.policy import save_policy


def main() -> None:
    run, dest = Path(sys.argv[1]), Path(sys.argv[2])
    tensors = load_file(str(run / "checkpoint.safetensors"))
    meta = json.loads((run / "checkpoint.json").read_text())
    prefix = "ema/" if any(k.startswith("ema/") for k in tensors) else "model/"
    model = {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
    if "assist" in meta["progress"]:  # the curriculum's assist at this checkpoint is what the policy runs with
        meta["config"]["env"]["assist"] = meta["progress"]["assist"]
    save_policy(model, meta["config"], meta["progress"]["samples"], dest / "policy.safetensors", meta["git_revision"])
    shutil.copy(run / "training_record.json", dest / "training_record.json")
    size = (dest / "policy.safetensors").stat().st_size / 1e6
    print(f"exported {dest / 'policy.safetensors'} ({size:.1f} MB) at {meta['progress']['samples']} samples")


if __name__ == "__main__":
    main()
