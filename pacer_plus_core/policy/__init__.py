"""Loading and running a trained policy file (``policy.safetensors``: fp16 actor + normaliser)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from safetensors import SafetensorError, safe_open

from pacer_plus_core.env.layout import observation_layout, observation_size


class PolicyError(ValueError):
    """A missing, tampered or incompatible policy file."""


class Policy:
    """Deterministic actor: raw observations ``(N, D)`` → actions ``(N, 69)``.

    Attributes:
        config: the training configuration stored in the file.
        samples: environment steps it was trained for.
    """

    def __init__(self, path: str | Path) -> None:
        from pacer_plus_core.training.networks import ActorCritic

        path = Path(path)
        if not path.is_file():
            raise PolicyError(f"{path}: no such policy file")
        try:
            with safe_open(str(path), framework="pt") as f:
                meta = f.metadata() or {}
                tensors = {k: f.get_tensor(k).float() for k in f.keys()}  # noqa: SIM118
            self.config = json.loads(meta["config"])
        except (SafetensorError, OSError, KeyError, ValueError) as exc:
            raise PolicyError(f"{path}: unreadable policy file ({exc})") from None
        ppo, env = self.config["ppo"], self.config["env"]
        with_prior = bool(env["with_prior"])
        block = observation_layout(with_prior)["height_map"].slice if ppo.get("height_map_embed") else None
        model = ActorCritic(observation_size(with_prior), 69, tuple(ppo["actor_hidden"]), tuple(ppo["critic_hidden"]),
                            embed_block=block, embed_dim=ppo.get("height_map_embed") or 32)  # fmt: skip
        own = {k: v for k, v in model.state_dict().items() if not k.startswith("critic")}
        bad = [k for k in own if k not in tensors or tensors[k].shape != own[k].shape]
        if bad:
            raise PolicyError(f"{path}: tensors missing or mis-shaped for this code: {bad[:4]}")
        model.load_state_dict({**model.state_dict(), **{k: tensors[k].to(own[k].dtype) for k in own}})
        self.model = model.eval()
        self.samples = int(meta.get("samples", 0))
        self.with_prior = with_prior
        self.residual = bool(env["residual_actions"])
        self.action_scale = float(env["action_scale"])

    @torch.no_grad()
    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions for raw observations."""
        return self.model.act(torch.from_numpy(np.asarray(obs, dtype=np.float32)), deterministic=True).numpy()
