"""Warm starts from a shipped or committed policy file: its actor and normaliser into a new trainer's network."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import torch
from safetensors import safe_open

from pacer_plus_core.env.layout import PREVIEW_WIDTH
from pacer_plus_core.policy import Policy
from pacer_plus_core.policy.networks import ActorCritic, tail_columns

log = logging.getLogger("pacer_plus.training")


def actor_from_policy(model: ActorCritic, cfg, path: Path, obs: np.ndarray) -> dict:
    """Load a policy file's actor, log std and observation normaliser into ``model`` (critic untouched).

    Args:
        model: the trainer's network, changed in place.
        cfg: the ``TrainConfig``; the file must have been trained with its action and observation
            settings (the assist, its gains and the physics may differ: a policy may be fine-tuned
            under another assist or physics). Preview inputs the file lacks start at zero weight.
        obs: the current observations (the normaliser's statistics for added inputs).

    Returns:
        ``{"progress": {"samples", "assist"}, "config"}`` of the file.

    Raises:
        ValueError: a file whose networks or action settings differ from ``cfg``'s.
    """
    policy = Policy(path)
    trained = {k: v for k, v in policy.env_overrides().items() if not k.startswith("assist") and k != "physics"}
    added = 0  # preview frames this config observes beyond the file's: their inputs start at zero weight
    if not policy.ref_preview and cfg.env.ref_preview:
        added = len(cfg.env.ref_preview)
        trained.pop("ref_preview")
        log.info("%s has no reference preview; its %d inputs start with zero weights", path, added)
    if policy.physics != cfg.env.physics:
        log.info("%s was trained with %s; this run simulates with %s", path, policy.physics, cfg.env.physics)
    differ = {k: (v, getattr(cfg.env, k)) for k, v in trained.items() if v != getattr(cfg.env, k)}
    if differ:
        raise ValueError(f"{path}: trained with other action/observation settings than this config "
                         f"(file, config): {differ}")  # fmt: skip
    with safe_open(str(path), framework="pt") as f:  # as stored (the normaliser is kept in fp64)
        theirs = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118
    own = model.state_dict()
    if added:
        theirs = widen_inputs(theirs, obs[:, -added * PREVIEW_WIDTH :], cfg.ppo.height_map_embed or 0)
    keys = [k for k in own if not k.startswith(("critic", "actor_side."))]  # the side layer starts at zero
    bad = [k for k in keys if theirs.get(k) is None or theirs[k].shape != own[k].shape]
    if bad:
        raise ValueError(f"{path}: its actor does not fit this config's networks ({bad[:3]}); "
                         f"set ppo.actor_hidden to the file's {policy.config['ppo']['actor_hidden']}")  # fmt: skip
    model.load_state_dict({**own, **{k: theirs[k].to(own[k].dtype) for k in keys}})
    return {"progress": {"samples": policy.samples, "assist": policy.assist}, "config": policy.config}


def widen_inputs(theirs: dict, extra_obs: np.ndarray, embed: int) -> dict:
    """A file's actor tensors for ``extra_obs.shape[1]`` more observation values at the end of the vector.

    The first actor layer gets zero weights for them, so the actions are unchanged until training
    moves those weights; the normaliser's statistics for them come from ``extra_obs`` (the
    environment's reset states), with the file's sample count.
    """
    extra = extra_obs.shape[1]
    out = dict(theirs)
    obs = torch.from_numpy(extra_obs).to(torch.float64)
    out["norm.mean"] = torch.cat([theirs["norm.mean"], obs.mean(0)])
    out["norm.var"] = torch.cat([theirs["norm.var"], obs.var(0, unbiased=False).clamp_min(1e-4)])
    w = theirs["actor.0.weight"]
    at = tail_columns(w.shape[1], 0, embed).stop  # where the tail goes
    out["actor.0.weight"] = torch.cat([w[:, :at], w.new_zeros(w.shape[0], extra), w[:, at:]], dim=1)
    return out
