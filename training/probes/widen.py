"""Widen a checkpoint's actor without changing what it computes (Net2WiderNet-style, zero fan-out).

    python training/probes/widen.py runs/SRC runs/DST 1024,512
    pacer-plus train --config C --out runs/NEW --init runs/DST --set ppo.actor_hidden=1024,512

New hidden units get PyTorch's default random fan-in and zero fan-out, so the widened actor gives
exactly the old actions (checked below on random inputs) while the new units receive gradients from
the first update on (Chen, Goodfellow & Shlens 2016, "Net2Net"; the zero fan-out variant). Tests
whether the actor's size limits the plateau without a run from scratch (training/LOG.md, session 8).
DST gets checkpoint.json (config with the new sizes) and checkpoint.safetensors (networks only).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file


def widen_actor(tensors: dict[str, torch.Tensor], hidden: tuple[int, ...], seed: int = 0) -> dict[str, torch.Tensor]:
    """``model/actor.*`` linear layers grown to ``hidden`` (each at least its old size)."""
    gen = torch.Generator().manual_seed(seed)
    out = dict(tensors)
    layers = sorted(int(k.split(".")[1]) for k in tensors if k.startswith("model/actor.") and k.endswith(".weight"))
    if len(layers) != len(hidden) + 1:
        raise ValueError(f"the actor has {len(layers) - 1} hidden layers, asked for {len(hidden)}")
    fan_in_new = None  # previous layer's (old, new) width
    for i, idx in enumerate(layers):
        w, b = tensors[f"model/actor.{idx}.weight"], tensors[f"model/actor.{idx}.bias"]
        rows_old, cols_old = w.shape
        rows = hidden[i] if i < len(hidden) else rows_old
        cols = fan_in_new[1] if fan_in_new else cols_old
        if rows < rows_old:
            raise ValueError(f"layer {idx}: {rows} < {rows_old}; widening only")
        with torch.no_grad():
            bound = 1.0 / cols**0.5
            new_w = (torch.rand(rows, cols, generator=gen) * 2 - 1) * bound
            new_w[:rows_old, :cols_old] = w
            new_w[:rows_old, cols_old:] = 0.0  # old units ignore the new ones: the function is kept
            if i == len(layers) - 1:
                new_w[:, cols_old:] = 0.0
            new_b = torch.zeros(rows)
            new_b[:rows_old] = b
        out[f"model/actor.{idx}.weight"], out[f"model/actor.{idx}.bias"] = new_w.contiguous(), new_b
        fan_in_new = (rows_old, rows)
    return out


def _actor(tensors: dict[str, torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    layers = sorted(int(k.split(".")[1]) for k in tensors if k.startswith("model/actor.") and k.endswith(".weight"))
    for j, idx in enumerate(layers):
        x = x @ tensors[f"model/actor.{idx}.weight"].T + tensors[f"model/actor.{idx}.bias"]
        if j < len(layers) - 1:
            x = torch.nn.functional.elu(x)
    return x


def main() -> int:
    src, dst, sizes = Path(sys.argv[1]), Path(sys.argv[2]), tuple(int(v) for v in sys.argv[3].split(","))
    tensors = load_file(str(src / "checkpoint.safetensors"))
    meta = json.loads((src / "checkpoint.json").read_text())
    keep = {k: v for k, v in tensors.items() if k.startswith(("model/", "disc/"))}
    wide = widen_actor(keep, sizes)
    x = torch.randn(256, keep["model/actor.0.weight"].shape[1])
    diff = float((_actor(keep, x) - _actor(wide, x)).abs().max())
    print(f"max action difference on 256 random inputs: {diff:.2e}")
    assert diff < 1e-5
    meta["config"]["ppo"]["actor_hidden"] = list(sizes)
    meta["optimizers"] = {}
    dst.mkdir(parents=True, exist_ok=True)
    save_file(wide, str(dst / "checkpoint.safetensors"))
    (dst / "checkpoint.json").write_text(json.dumps(meta, indent=1))
    print(f"wrote {dst}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
