"""Export the shippable policy (fp16 actor + normaliser) from a run's training checkpoint.

    .venv/bin/python training/export_policy.py runs/NAME training/runs/NAME

Writes ``policy.safetensors`` (no pickle, config and sample count in its metadata) and a copy of
the run's ``training_record.json`` into the destination folder.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file


def main() -> None:
    run, dest = Path(sys.argv[1]), Path(sys.argv[2])
    tensors = load_file(str(run / "checkpoint.safetensors"))
    meta = json.loads((run / "checkpoint.json").read_text())
    keep = {k[len("model/") :]: v for k, v in tensors.items() if k.startswith("model/") and "critic" not in k}
    keep = {k: (v.half() if v.dtype == torch.float32 else v) for k, v in keep.items()}
    dest.mkdir(parents=True, exist_ok=True)
    save_file(keep, str(dest / "policy.safetensors"),
              metadata={"config": json.dumps(meta["config"]), "samples": str(meta["progress"]["samples"]),
                        "git_revision": meta["git_revision"]})  # fmt: skip
    shutil.copy(run / "training_record.json", dest / "training_record.json")
    size = (dest / "policy.safetensors").stat().st_size / 1e6
    print(f"exported {dest / 'policy.safetensors'} ({size:.1f} MB) at {meta['progress']['samples']} samples")


if __name__ == "__main__":
    main()
