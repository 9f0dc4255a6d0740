"""Networks: Gaussian actor, critic, AMP discriminator, running observation normaliser."""

from __future__ import annotations

import torch
from torch import nn


def mlp(sizes: tuple[int, ...], activation: type[nn.Module] = nn.ELU, out_gain: float = 1.0,
        init: bool = True) -> nn.Sequential:  # fmt: skip
    """Linear layers with ``activation`` between them (none after the last).

    ``init``: orthogonal weights, zero biases; off when the weights are loaded next (the QR
    decompositions of an orthogonal init cost ~2 s for the actor here).
    """
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        lin = nn.Linear(sizes[i], sizes[i + 1])
        last = i == len(sizes) - 2
        if init:
            nn.init.orthogonal_(lin.weight, gain=out_gain if last else 2**0.5)
            nn.init.zeros_(lin.bias)
        layers.append(lin)
        if not last:
            layers.append(activation())
    return nn.Sequential(*layers)


class RunningNorm(nn.Module):
    """Running mean / variance of observations (parallel Welford update), saved with the model.

    ``forward`` returns ``clip((x - mean) / sqrt(var + eps), -clip, clip)``.
    """

    def __init__(self, size: int, clip: float = 5.0, eps: float = 1e-4) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("var", torch.ones(size, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(eps, dtype=torch.float64))
        self.clip = clip

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold a batch ``(B, size)`` into the statistics."""
        x = x.to(torch.float64)
        b_mean, b_var, b_count = x.mean(0), x.var(0, unbiased=False), x.shape[0]
        delta = b_mean - self.mean
        total = self.count + b_count
        self.mean += delta * b_count / total
        m2 = self.var * self.count + b_var * b_count + delta**2 * self.count * b_count / total
        self.var = m2 / total
        self.count = total

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Normalise (float32 out)."""
        y = (x - self.mean.to(x.dtype)) / torch.sqrt(self.var.to(x.dtype) + 1e-8)
        return torch.clamp(y, -self.clip, self.clip)

    def denormalize(self, y: torch.Tensor) -> torch.Tensor:
        """The inverse of ``forward`` (where it did not clip)."""
        return y * torch.sqrt(self.var.to(y.dtype) + 1e-8) + self.mean.to(y.dtype)


class SplitEncoder(nn.Module):
    """Passes most of the observation through and embeds one block (the 20×20 height map) small.

    The paper encodes its height map with a CNN; a linear embedding of 400 → ``embed`` values keeps
    the first layer of both MLPs a quarter smaller, which is most of their cost on a CPU.
    """

    def __init__(self, obs_dim: int, block: slice | None, embed: int = 32) -> None:
        super().__init__()
        self.block = block
        if block is None:
            self.out_dim = obs_dim
            return
        self.embed = nn.Sequential(nn.Linear(block.stop - block.start, embed), nn.ELU())
        self.out_dim = obs_dim - (block.stop - block.start) + embed

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Encoded features."""
        if self.block is None:
            return x
        b = self.block
        return torch.cat([x[:, : b.start], x[:, b.stop :], self.embed(x[:, b])], dim=-1)


def tail_columns(width: int, count: int, embed_dim: int = 0) -> slice:
    """Columns of a first layer of input ``width`` that see the observation's last ``count`` values.

    ``SplitEncoder`` puts the embedded block's ``embed_dim`` features (0: none) after the values it
    passes through, so the observation's tail sits just before them.
    """
    end = width - embed_dim
    return slice(end - count, end)


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs on normalised observations; state-independent log std.

    The critic predicts *normalised* values: ``value`` de-normalises them with the running mean
    and variance of the returns in ``critic_norm`` (identity until the trainer updates it, which it
    does with ``ppo.value_norm``; rl_games' ``normalize_value``, used by PHC and PACER). Without it
    the values (tens, with rewards near 1 per step and γ = 0.99) have to be reached by the last
    layer in steps of the clipped value update.
    """

    optional_state_prefixes = ("critic_norm.", "actor_side.")
    """State that checkpoints written before it existed may lack (left at the identity / zero)."""

    def __init__(self, obs_dim: int, act_dim: int, actor_hidden: tuple[int, ...], critic_hidden: tuple[int, ...],
                 init_log_std: float = -1.0, embed_block: slice | None = None,
                 embed_dim: int = 32, side_inputs: int = 0, init: bool = True) -> None:  # fmt: skip
        super().__init__()
        self.side_inputs = side_inputs
        """The last ``side_inputs`` observation values also feed the actor's first layer through
        ``actor_side`` (zero at first), a separate parameter that the trainer may give a larger learning
        rate (``ppo.side_lr_scale``): new inputs of a warm-started actor learn at a useful rate. The sum
        of the two is one linear map: ``fold_side`` writes it into ``actor.0.weight`` for policy files."""
        self.actor_side = nn.Linear(side_inputs, actor_hidden[0], bias=False) if side_inputs else None
        if self.actor_side is not None:
            nn.init.zeros_(self.actor_side.weight)
        self.norm = RunningNorm(obs_dim)
        self.actor_enc = SplitEncoder(obs_dim, embed_block, embed_dim)
        self.critic_enc = SplitEncoder(obs_dim, embed_block, embed_dim)
        self.actor = mlp((self.actor_enc.out_dim, *actor_hidden, act_dim), out_gain=0.01, init=init)
        self.critic = mlp((self.critic_enc.out_dim, *critic_hidden, 1), out_gain=1.0, init=init)
        self.log_std = nn.Parameter(torch.full((act_dim,), init_log_std))
        self.critic_norm = RunningNorm(1, clip=float("inf"))

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
        """Action distribution for raw observations."""
        mean = self._actor_mean(self.norm(obs))
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean))

    def _actor_mean(self, x: torch.Tensor) -> torch.Tensor:
        if self.actor_side is None:
            return self.actor(self.actor_enc(x))
        h = self.actor[0](self.actor_enc(x)) + self.actor_side(x[:, -self.side_inputs :])
        return self.actor[1:](h)

    def value_normalized(self, obs: torch.Tensor) -> torch.Tensor:
        """The critic's output ``(B,)``: values in ``critic_norm``'s units."""
        return self.critic(self.critic_enc(self.norm(obs))).squeeze(-1)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """State values ``(B,)``."""
        return self.denormalize_value(self.value_normalized(obs))

    def normalize_value(self, v: torch.Tensor) -> torch.Tensor:
        """Values ``(B,)`` into the critic's units."""
        return self.critic_norm(v[:, None]).squeeze(-1)

    def denormalize_value(self, v: torch.Tensor) -> torch.Tensor:
        """The critic's units into values ``(B,)``."""
        return self.critic_norm.denormalize(v)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        """Actions for raw observations (the mean when deterministic)."""
        mean = self._actor_mean(self.norm(obs))
        return mean if deterministic else mean + self.log_std.exp() * torch.randn_like(mean)


def fold_side(state: dict[str, torch.Tensor], embed_dim: int = 0) -> dict[str, torch.Tensor]:
    """An ``ActorCritic`` state dict with ``actor_side`` added into ``actor.0.weight`` (same actions).

    ``embed_dim``: the height-map embedding's width (``ppo.height_map_embed``), whose features follow
    the passed-through observation values in the first layer's input.
    """
    if "actor_side.weight" not in state:
        return state
    out = {k: v for k, v in state.items() if k != "actor_side.weight"}
    side = state["actor_side.weight"]
    w = state["actor.0.weight"].clone()
    w[:, tail_columns(w.shape[1], side.shape[1], embed_dim)] += side.to(w.dtype)
    out["actor.0.weight"] = w
    return out


class Discriminator(nn.Module):
    """AMP discriminator: logit of "this transition comes from the motion data"."""

    def __init__(self, in_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.norm = RunningNorm(in_dim)
        self.net = mlp((in_dim, *hidden, 1), activation=nn.ReLU)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits ``(B,)``."""
        return self.net(self.norm(x)).squeeze(-1)
