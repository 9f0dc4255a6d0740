"""PPO pieces as pure functions: GAE with time-out bootstrapping and the clipped losses."""

from __future__ import annotations

import numpy as np
import torch

from pacer_plus_core.env.mirror import mirrored


def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation over a ``(T, N)`` rollout.

    Time-outs are handled by the caller by adding ``gamma * V(final_obs)`` to the reward of the
    truncated step (then ``dones`` is 1 there too): the episode's continuation value is kept
    without bootstrapping through the reset.

    Args:
        rewards, values, dones: ``(T, N)``; ``dones[t]`` is 1 if the episode ended after step t.
        last_value: ``(N,)`` value of the observation after the last step.
        gamma, lam: discount and GAE lambda.

    Returns:
        ``(advantages, returns)``, both ``(T, N)``.
    """
    t_len = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(last_value)
    for t in reversed(range(t_len)):
        next_value = last_value if t == t_len - 1 else values[t + 1]
        not_done = 1.0 - dones[t]
        delta = rewards[t] + gamma * next_value * not_done - values[t]
        last = delta + gamma * lam * not_done * last
        adv[t] = last
    return adv, adv + values


def ppo_losses(
    new_log_prob: torch.Tensor,
    old_log_prob: torch.Tensor,
    advantages: torch.Tensor,
    values: torch.Tensor,
    old_values: torch.Tensor,
    returns: torch.Tensor,
    action_mean: torch.Tensor,
    clip: float = 0.2,
    value_clip: float = 0.2,
    bound: float = 1.0,
) -> dict[str, torch.Tensor]:
    """Clipped surrogate, clipped value loss and the bounds loss (actions kept within ±bound).

    Returns:
        ``policy``, ``value``, ``bounds`` losses and diagnostics ``approx_kl``, ``clip_frac``.
    """
    ratio = torch.exp(new_log_prob - old_log_prob)
    s1 = ratio * advantages
    s2 = torch.clamp(ratio, 1 - clip, 1 + clip) * advantages
    policy = -torch.min(s1, s2).mean()
    v_clipped = old_values + torch.clamp(values - old_values, -value_clip, value_clip)
    value = 0.5 * torch.max((values - returns) ** 2, (v_clipped - returns) ** 2).mean()
    bounds = (torch.relu(action_mean - bound) ** 2 + torch.relu(-bound - action_mean) ** 2).sum(-1).mean()
    with torch.no_grad():
        log_ratio = new_log_prob - old_log_prob
        approx_kl = ((ratio - 1) - log_ratio).mean()
        clip_frac = ((ratio - 1).abs() > clip).float().mean()
    return {"policy": policy, "value": value, "bounds": bounds, "approx_kl": approx_kl, "clip_frac": clip_frac}


def ppo_epochs(model, opt: torch.optim.Optimizer, batch: tuple, value_fn, p, rng: np.random.Generator, warmup: bool,
               with_prior: bool, preview: int) -> dict[str, float]:  # fmt: skip
    """``p.epochs`` passes of clipped PPO over a flat rollout batch, in shuffled minibatches.

    Args:
        model: the ``ActorCritic`` (``distribution``), trained in place with ``opt``.
        batch: ``(obs, act, logp_old, val_old, adv, ret)``, one row per sample.
        value_fn: the critic's output in the units of ``val_old`` and ``ret``.
        p: the ``PPOConfig`` (epochs, minibatch, clip, coefficients).
        warmup: train only the critic (the actor gets no gradient).
        with_prior, preview: the observation layout, for the mirror-symmetry loss (``p.sym_coef``).

    Returns:
        The last minibatch's losses (``loss/*``) and the update's KL from the acting policy.
    """
    obs, act, logp_old, val_old, adv, ret = batch
    total = obs.shape[0]
    stats: dict[str, float] = {}
    for _ in range(p.epochs):
        perm = torch.from_numpy(rng.permutation(total))
        for start in range(0, total, p.minibatch):
            idx = perm[start : start + p.minibatch]
            dist = model.distribution(obs[idx])
            a = adv[idx]
            a = (a - a.mean()) / (a.std() + 1e-8)
            out = ppo_losses(dist.log_prob(act[idx]).sum(-1), logp_old[idx], a, value_fn(obs[idx]),
                             val_old[idx], ret[idx], dist.mean, p.clip, p.value_clip)  # fmt: skip
            entropy = dist.entropy().sum(-1).mean()
            if warmup:  # only the critic: the actor's parameters get no gradient
                loss = p.value_coef * out["value"]
            else:
                loss = out["policy"] + p.value_coef * out["value"] + p.bounds_coef * out["bounds"]
                loss = loss - p.entropy_coef * entropy
                if p.sym_coef > 0:
                    mirror = mirrored(lambda x: model.distribution(x).mean, obs[idx], with_prior, preview)
                    out["sym"] = ((dist.mean - mirror) ** 2).mean()
                    loss = loss + p.sym_coef * out["sym"]
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), p.max_grad_norm)
            opt.step()
            stats = {f"loss/{k}": float(v.detach()) for k, v in out.items()}
            stats["loss/entropy"] = float(entropy.detach())
    with torch.no_grad():  # how far the whole update moved the policy from the one that acted
        log_ratio = model.distribution(obs).log_prob(act).sum(-1) - logp_old
        stats["loss/update_kl"] = float(((log_ratio.exp() - 1) - log_ratio).mean())
    return stats
