"""Average the weights of policy files from one run (uniform weight averaging of its snapshots).

    python training/average_policies.py OUT.safetensors P1.safetensors P2.safetensors ...

Consecutive checkpoints of a run trained with small PPO steps (update KL ~0.01) lie close in weight
space while their deterministic scores wander by ±15 frames on the falls-only suites; their mean
scores at the top of that band without picking a checkpoint on noise (training/lab/LOG.md, 2026-12-15;
the idea of stochastic weight averaging, Izmailov et al. 2018, applied to saved snapshots). Every
tensor is averaged, the observation normaliser included; the files must share one configuration
(the assist level may differ along a run; the last file's is kept).
The output keeps the last file's metadata and lists its sources under ``averaged_from``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import torch
from safetensors import safe_open
from safetensors.torch import load_file, save_file


def _comparable(config: dict) -> dict:
    """The configuration without what may change along one run (the assist curriculum's level)."""
    env = {k: v for k, v in config.get("env", {}).items() if k != "assist"}
    return {**config, "env": env}


def average(files: list[Path], out: Path) -> Path:
    """Write the mean of the policy files' tensors to ``out``.

    Raises:
        ValueError: fewer than two files, or files of different configurations or shapes.
    """
    if len(files) < 2:
        raise ValueError("give at least two policy files")
    metas = [safe_open(str(f), "pt").metadata() for f in files]
    configs = {json.dumps(_comparable(json.loads(m["config"])), sort_keys=True) for m in metas}
    if len(configs) != 1:
        raise ValueError("the policy files come from different configurations")
    tensors = [load_file(str(f)) for f in files]
    keys = tensors[0].keys()
    if any(t.keys() != keys or any(t[k].shape != tensors[0][k].shape for k in keys) for t in tensors):
        raise ValueError("the policy files hold different tensors")
    mean = {}
    for k in keys:
        stacked = torch.stack([t[k].double() for t in tensors])
        mean[k] = stacked.mean(dim=0).to(tensors[-1][k].dtype).contiguous()
    meta = dict(metas[-1])
    meta["averaged_from"] = json.dumps([{"file": f.name, "samples": m["samples"]} for f, m in zip(files, metas, strict=True)])
    out.parent.mkdir(parents=True, exist_ok=True)
    save_file(mean, str(out), metadata=meta)
    return out


if __name__ == "__main__":
    if len(sys.argv) < 4:
        raise SystemExit(__doc__)
    print(average([Path(p) for p in sys.argv[2:]], Path(sys.argv[1])))
