"""The policy's actor in numpy: what the runtime runs, without torch.

The same function as ``networks.ActorCritic.act(obs, deterministic=True)`` (the trainer's torch
network): the running normaliser, the height map's linear embedding (``SplitEncoder``) and the
ELU MLP, in float32. A policy file holds exactly these tensors (``save_policy``), so running one
needs numpy and safetensors only: the runtime, the ROS node and the SUMO bridge start without
importing torch (seconds here), and a small batch (one row per physics pedestrian) costs a few
matrix products instead of a torch dispatch per layer.
"""

from __future__ import annotations

import numpy as np


def _elu(x: np.ndarray) -> np.ndarray:
    return np.where(x > 0.0, x, np.expm1(np.minimum(x, 0.0)))


def actor_shapes(obs_dim: int, act_dim: int, hidden: tuple[int, ...], block: slice | None,
                 embed_dim: int) -> dict[str, tuple[int, ...]]:  # fmt: skip
    """The tensor names and shapes of an actor (the ``ActorCritic`` state-dict keys a policy file holds)."""
    shapes: dict[str, tuple[int, ...]] = {"norm.mean": (obs_dim,), "norm.var": (obs_dim,), "norm.count": (),
                                          "log_std": (act_dim,)}  # fmt: skip
    width = obs_dim
    if block is not None:
        n = block.stop - block.start
        shapes["actor_enc.embed.0.weight"], shapes["actor_enc.embed.0.bias"] = (embed_dim, n), (embed_dim,)
        width = obs_dim - n + embed_dim
    sizes = (width, *hidden, act_dim)
    for k in range(len(sizes) - 1):  # nn.Sequential numbering: Linear, ELU, Linear, ...
        shapes[f"actor.{2 * k}.weight"], shapes[f"actor.{2 * k}.bias"] = (sizes[k + 1], sizes[k]), (sizes[k + 1],)
    return shapes


class Actor:
    """Deterministic actions ``(N, act_dim)`` for raw observations ``(N, obs_dim)``.

    Args:
        tensors: the actor's tensors by ``actor_shapes`` name (any float dtype).
        block: the observation columns the embedding takes (None: no embedding).
        clip: the normaliser's clip (``RunningNorm.clip``).
    """

    def __init__(self, tensors: dict[str, np.ndarray], block: slice | None, clip: float = 5.0) -> None:
        f32 = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in tensors.items()}
        self.mean = f32["norm.mean"]
        self.inv_std = (1.0 / np.sqrt(np.asarray(tensors["norm.var"], dtype=np.float64) + 1e-8)).astype(np.float32)
        self.clip = np.float32(clip)
        self.block = block
        self.embed = (f32["actor_enc.embed.0.weight"].T.copy(), f32["actor_enc.embed.0.bias"]) if block else None
        n = sum(1 for k in f32 if k.startswith("actor.") and k.endswith(".weight"))
        self.layers = [(f32[f"actor.{2 * k}.weight"].T.copy(), f32[f"actor.{2 * k}.bias"]) for k in range(n)]
        self.obs_dim = self.mean.shape[0]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions ``(N, act_dim)`` float32."""
        x = np.clip((np.asarray(obs, dtype=np.float32) - self.mean) * self.inv_std, -self.clip, self.clip)
        if self.embed is not None:
            b = self.block
            e = _elu(x[:, b] @ self.embed[0] + self.embed[1])
            x = np.concatenate([x[:, : b.start], x[:, b.stop :], e], axis=1)
        for k, (w, bias) in enumerate(self.layers):
            x = x @ w + bias
            if k < len(self.layers) - 1:
                x = _elu(x)
        return x
