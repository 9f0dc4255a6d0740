"""Checkpoints without pickle: tensors in safetensors, everything else in JSON beside them.

``save`` writes ``<dir>/checkpoint.safetensors`` (model, optimiser state tensors, torch RNG) and
``<dir>/checkpoint.json`` (optimiser scalars, numpy RNG state, counters, config). ``load`` checks
that every expected tensor is present and shaped as the model needs, so a truncated or tampered
file fails with a clear message instead of loading garbage.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from pacer_plus_core.policy import save_policy
from pacer_plus_core.training.config import with_recorded_physics


class CheckpointError(ValueError):
    """A missing, truncated or mismatched checkpoint."""


def _flatten_optimizer(opt: torch.optim.Optimizer, prefix: str) -> tuple[dict[str, torch.Tensor], dict]:
    state = opt.state_dict()
    tensors, meta = {}, {"param_groups": state["param_groups"], "state": {}}
    for pid, entry in state["state"].items():
        meta["state"][str(pid)] = {}
        for k, v in entry.items():
            if torch.is_tensor(v):
                tensors[f"{prefix}.{pid}.{k}"] = v.detach().clone()
                meta["state"][str(pid)][k] = "tensor"
            else:
                meta["state"][str(pid)][k] = v
    return tensors, meta


def _restore_optimizer(opt: torch.optim.Optimizer, tensors: dict, meta: dict, prefix: str) -> None:
    state = {}
    for pid, entry in meta["state"].items():
        state[int(pid)] = {k: tensors[f"{prefix}.{pid}.{k}"] if v == "tensor" else v for k, v in entry.items()}
    opt.load_state_dict({"state": state, "param_groups": meta["param_groups"]})


def save(directory: Path, modules: dict[str, torch.nn.Module], optimizers: dict[str, torch.optim.Optimizer],
         extra: dict) -> Path:  # fmt: skip
    """Write a checkpoint atomically (temporary files renamed into place); returns the tensor file."""
    directory.mkdir(parents=True, exist_ok=True)
    tensors: dict[str, torch.Tensor] = {}
    meta: dict = {"optimizers": {}, **extra}
    for name, module in modules.items():
        for k, v in module.state_dict().items():
            tensors[f"{name}/{k}"] = v.detach().contiguous().clone()
    for name, opt in optimizers.items():
        t, m = _flatten_optimizer(opt, f"opt/{name}")
        tensors.update(t)
        meta["optimizers"][name] = m
    tensors["rng/torch"] = torch.get_rng_state()
    st, js = directory / "checkpoint.safetensors", directory / "checkpoint.json"
    save_file(tensors, str(st) + ".tmp")
    Path(str(js) + ".tmp").write_text(json.dumps(meta, indent=1))
    os.replace(str(st) + ".tmp", st)
    os.replace(str(js) + ".tmp", js)
    return st


def load(directory: Path, modules: dict[str, torch.nn.Module],
         optimizers: dict[str, torch.optim.Optimizer] | None = None,
         optional_modules: tuple[str, ...] = ()) -> dict:  # fmt: skip
    """Restore modules (and optimisers, torch RNG) in place; returns the JSON metadata.

    A module named in ``optional_modules`` of which the checkpoint holds no tensor at all (saved before
    it existed) is left as it is and listed under the metadata's ``missing_modules``.

    Raises:
        CheckpointError: for a missing, unreadable, truncated or mismatched checkpoint.
    """
    st, js = directory / "checkpoint.safetensors", directory / "checkpoint.json"
    if not st.is_file() or not js.is_file():
        raise CheckpointError(f"{directory}: no checkpoint (expected checkpoint.safetensors and checkpoint.json)")
    try:
        tensors = load_file(str(st))
        meta = json.loads(js.read_text())
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(f"{st}: unreadable checkpoint ({exc})") from None
    meta["missing_modules"] = []
    for name, module in modules.items():
        expected = module.state_dict()
        got = {k[len(name) + 1 :]: v for k, v in tensors.items() if k.startswith(f"{name}/")}
        if not got and name in optional_modules:
            meta["missing_modules"].append(name)
            continue
        optional = tuple(getattr(module, "optional_state_prefixes", ()))
        missing = [k for k in expected if k not in got and not (optional and k.startswith(optional))]
        wrong = [k for k in expected if k in got and got[k].shape != expected[k].shape]
        if missing or wrong:
            raise CheckpointError(f"{st}: {name} does not match the model (missing {missing[:3]}, "
                                  f"mis-shaped {wrong[:3]})")  # fmt: skip
        module.load_state_dict({**expected, **got})
    for name, opt in (optimizers or {}).items():
        _restore_optimizer(opt, tensors, meta["optimizers"][name], f"opt/{name}")
    if "rng/torch" in tensors:
        torch.set_rng_state(tensors["rng/torch"])
    return meta


def git_revision() -> str:
    """The project's git commit (``unknown`` outside a checkout)."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).parent).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def export_checkpoint(directory: Path, path: Path, raw: bool = False) -> Path:
    """The shipped policy file of a run directory's checkpoint, without building an environment.

    Reads only ``checkpoint.json`` and ``checkpoint.safetensors`` (a snapshot of those two files is
    enough, unlike ``--resume``, which also needs the environment state). A run with
    ``ppo.ema_decay`` exports its weight average unless ``raw`` (the current iterate).

    Raises:
        CheckpointError: the files are missing or hold no model.
    """
    directory = Path(directory)
    try:
        meta = json.loads((directory / "checkpoint.json").read_text())
        tensors = load_file(str(directory / "checkpoint.safetensors"))
    except (OSError, ValueError, SafetensorError) as exc:
        raise CheckpointError(f"{directory}: cannot read the checkpoint ({exc})") from exc
    prefix = "model/" if raw or not any(k.startswith("ema/") for k in tensors) else "ema/"
    model = {k.removeprefix(prefix): v for k, v in tensors.items() if k.startswith(prefix)}
    if not model:
        raise CheckpointError(f"{directory}: the checkpoint holds no model tensors")
    cfg = with_recorded_physics(dict(meta["config"]))
    cfg["env"] = {**cfg["env"], "assist": float(meta["progress"].get("assist", cfg["env"].get("assist", 0.0)))}
    return save_policy(model, cfg, int(meta["progress"]["samples"]), path, meta.get("git_revision"))
