"""Training configurations as code: frozen dataclasses, two presets, YAML / CLI overrides.

``cpu``: planner prior in the observation, residual PD targets around the reference, small
networks and few epochs (what 2 CPU cores can train). ``paper``: no prior, absolute PD targets,
AMP-weighted reward and the paper's larger networks. Overrides are ``dotted.key=value`` pairs
(from ``--set`` or a YAML mapping) applied with ``dataclasses.replace``; defaults are never
restated.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pacer_plus_core.env.pedestrian_env import EnvConfig
from pacer_plus_core.env.rewards import RewardConfig, TerminationConfig


@dataclass(frozen=True)
class PPOConfig:
    """PPO and AMP hyper-parameters.

    Attributes:
        horizon: steps per environment per iteration.
        epochs: passes over each rollout.
        minibatch: samples per gradient step.
        lr: Adam learning rate (linearly decayed to ``lr_final`` over ``max_samples``, unless
            ``kl_target`` adapts it).
        kl_target: adaptive learning rate (after rl_games' ``adaptive`` schedule; PHC / PACER+ use
            a threshold of 0.008): after each iteration's update the rate is divided by 1.5 when the
            approximate KL between the updated policy and the one that collected the rollout
            exceeds twice this, multiplied by 1.5 when it is under half of it, within
            ``lr_min`` … ``lr_max``. 0: the linear schedule.
        side_lr_scale: with ``env.ref_preview``, the preview's inputs also reach the actor through a
            separate zero-initialised layer (``networks.ActorCritic.side_inputs``) trained at this
            multiple of the learning rate: a warm start's new inputs otherwise grow at Adam's
            per-weight rate, far too slowly to matter within a run (training/lab/LOG.md, 2026-12-18).
            0: no separate layer.
        gamma, lam: discount and GAE lambda.
        clip, value_clip: PPO clipping.
        value_coef, bounds_coef, entropy_coef: loss weights.
        value_norm: the critic learns returns normalised by their running mean and variance (and
            the value clip acts in those units); off, it learns the raw returns (the first runs).
        max_grad_norm: gradient clipping.
        actor_hidden, critic_hidden, disc_hidden: layer sizes.
        init_log_std: initial action log std.
        sym_coef: weight of the symmetry loss, the mean squared difference between the actor's mean
            action and the mirror of its mean action on the mirrored observation (``env/mirror.py``;
            PACER+ trains with one, ``motion_sym_loss``). 0: off, as before.
        critic_warmup: on a warm start from a policy file (``--init FILE.safetensors``, which carries
            no critic), this many first iterations update only the fresh critic, at
            ``critic_warmup_lr``, so that the actor's first steps follow a fitted value function.
        critic_warmup_lr: the critic's learning rate during that warm-up.
        ema_decay: keep an exponential moving average of the network weights, updated after every
            actor update with this decay per iteration (0: off; 0.995 averages over ~200
            iterations). The average is what the periodic check scores and what the run exports:
            averaged snapshots scored 10-20 frames above the snapshots themselves
            (``training/lab/LOG.md``, 2026-12-15 to 2026-12-17). Normaliser statistics are copied, not averaged.
        height_map_embed: embed the 400 height-map values into this many (0: feed them raw).
        amp: train a discriminator and feed its style reward to the environment.
        disc_lr, disc_batch, disc_steps, replay_size, gp_weight: discriminator settings (steps
            per iteration).
        assist_target_steps: the assist curriculum lowers the environment's virtual assistant
            while episodes end in failure less often than once per this many steps.
        assist_decay: relative decrease of the assist per qualifying iteration.
        assist_floor: below this the assist is switched off for good.
        assist_failures: the termination kinds (``Termination`` names) the curriculum counts as
            failures. Falls only: tracked-joint terminations outnumbered falls 4.5:1 in ``cpu_v3``
            and held the assist at 0.52 although falls were rare (``training/lab/LOG.md``).
    """

    horizon: int = 32
    epochs: int = 2
    minibatch: int = 2048
    lr: float = 3e-4
    lr_final: float = 1e-4
    kl_target: float = 0.0
    side_lr_scale: float = 0.0
    lr_min: float = 1e-6
    lr_max: float = 1e-2
    gamma: float = 0.99
    lam: float = 0.95
    clip: float = 0.2
    value_clip: float = 0.2
    value_coef: float = 1.0
    value_norm: bool = False
    bounds_coef: float = 10.0
    entropy_coef: float = 0.0
    max_grad_norm: float = 1.0
    actor_hidden: tuple[int, ...] = (512, 256)
    critic_hidden: tuple[int, ...] = (256, 256)
    disc_hidden: tuple[int, ...] = (256, 128)
    init_log_std: float = -1.2
    sym_coef: float = 0.0
    critic_warmup: int = 100
    critic_warmup_lr: float = 3e-4
    ema_decay: float = 0.0
    height_map_embed: int = 0
    amp: bool = True
    disc_lr: float = 1e-4
    disc_batch: int = 512
    disc_steps: int = 1
    replay_size: int = 100_000
    gp_weight: float = 5.0
    assist_target_steps: int = 150
    assist_decay: float = 0.02
    assist_floor: float = 0.02
    assist_failures: tuple[str, ...] = ("fall",)


@dataclass(frozen=True)
class TrainConfig:
    """A whole training run.

    Attributes:
        name: preset name.
        env: environment settings.
        ppo: optimiser settings.
        max_samples: stop after this many environment steps.
        checkpoint_minutes: wall minutes between checkpoints.
        log_every: iterations between progress lines.
        seed: torch seed (the environment has its own in ``env.seed``).
        threads: torch threads.
        eval_every: iterations between the deterministic survival checks, with the current assist
            and unassisted (0: never); logged as ``eval/*`` and kept in the record.
        eval_envs, eval_steps: rollouts per check and their length (control steps).
    """

    name: str = "cpu"
    env: EnvConfig = field(default_factory=EnvConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    max_samples: int = 50_000_000
    checkpoint_minutes: float = 5.0
    log_every: int = 5
    seed: int = 0
    threads: int = 2
    eval_every: int = 100
    eval_envs: int = 32
    eval_steps: int = 150


def preset(name: str) -> TrainConfig:
    """The ``cpu`` or ``paper`` configuration."""
    if name == "cpu":
        # tracked-joint termination at PHC's evaluation distance (0.5 m) rather than 0.3 m: PACER+
        # switches its 0.25 m termination on only after 10k epochs, far beyond a CPU run
        # full virtual assistant at the start, lowered by the curriculum (training/lab/LOG.md, cpu_v3)
        env = EnvConfig(termination=TerminationConfig(max_joint_error=0.5), assist=1.0)
        return TrainConfig(name="cpu", env=env, ppo=PPOConfig(init_log_std=-2.0))
    if name == "paper":
        env = EnvConfig(with_prior=False, residual_actions=False, action_scale=3.14159,
                        reward=RewardConfig(w_traj=0.25, w_motion=0.25, w_prior=0.0, w_amp=0.5))  # fmt: skip
        ppo = PPOConfig(epochs=6, actor_hidden=(2048, 1024), critic_hidden=(2048, 1024), disc_hidden=(1024, 512),
                        lr=2e-5, lr_final=2e-5, init_log_std=-2.9, height_map_embed=32)  # fmt: skip
        return TrainConfig(name="paper", env=env, ppo=ppo)
    raise ValueError(f"unknown config {name!r}; valid: cpu, paper")


RETIRED = {"env.reward.alive_bonus": 0.0, "env.reward.local_pos": False, "env.reward.k_feet": 40.0,
           "env.reward.w_feet": 0.0, "ppo.warm_log_std": None, "env.assist_share": 1.0, "env.hard_start_share": 0.0,
           "env.hard_start_window": 60, "ppo.noise_corr": 0.0}  # fmt: skip
"""Settings that were tried, closed (``training/lab/LOG.md``) and deleted, with the value that meant
"off": a saved run config that has them at that value still resumes (``without_retired``)."""


def without_retired(flat: list[tuple[str, object]]) -> list[tuple[str, object]]:
    """A saved run config's ``(key, value)`` pairs without the retired settings it holds at their "off".

    Raises:
        ValueError: the run used a retired setting (it cannot be continued as it was trained).
    """
    used = [f"{k}={v!r}" for k, v in flat if k in RETIRED and v != RETIRED[k]]
    if used:
        raise ValueError(f"the run uses retired settings ({', '.join(used)}); continue it with the commit that "
                         "trained it (its training_record.json names it)")  # fmt: skip
    return [(k, v) for k, v in flat if k not in RETIRED]


def _parse_value(current, text: str):
    if isinstance(current, bool):
        if text.lower() in ("1", "true", "yes"):
            return True
        if text.lower() in ("0", "false", "no"):
            return False
        raise ValueError(f"expected a boolean, got {text!r}")
    if isinstance(current, tuple):
        items = [v.strip() for v in str(text).replace("(", "").replace(")", "").split(",") if v.strip()]
        if current and all(isinstance(v, str) for v in current):
            return tuple(items)
        kind = float if any(isinstance(v, float) for v in current) else int
        return tuple(kind(float(v)) for v in items)
    if isinstance(current, int):
        return int(float(text))
    if isinstance(current, float):
        return float(text)
    return type(current)(text) if current is not None else yaml.safe_load(text)


def override(cfg, key: str, value):
    """A copy of ``cfg`` with the dotted field ``key`` set (string values are parsed)."""
    head, _, rest = key.partition(".")
    names = {f.name for f in dataclasses.fields(cfg)}
    if head not in names:
        raise ValueError(f"unknown setting {key!r}; {type(cfg).__name__} has: {', '.join(sorted(names))}")
    current = getattr(cfg, head)
    if rest:
        return dataclasses.replace(cfg, **{head: override(current, rest, value)})
    new = _parse_value(current, value) if isinstance(value, str) else value
    if isinstance(current, tuple) and isinstance(new, list | tuple):
        new = tuple(tuple(x) if isinstance(x, list) else x for x in new)
    return dataclasses.replace(cfg, **{head: new})


def _flatten(mapping: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in mapping.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _base_file(path: Path, base: str) -> Path | None:
    """The YAML file a config's ``base`` names (relative to the config's folder), or None for a preset."""
    if not base.endswith((".yaml", ".yml")):
        return None
    for candidate in (path.parent / base, Path(base)):
        if candidate.is_file():
            return candidate
    raise ValueError(f"{path}: base {base!r} is not a file (next to it or from here)")


def load_config(name_or_path: str, overrides: list[str] | None = None, _seen: tuple[Path, ...] = ()) -> TrainConfig:
    """A preset name or a YAML file, then ``key=value`` pairs.

    A YAML file has ``base:`` (a preset or another YAML file, default ``cpu``) and nested overrides.
    """
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        doc = yaml.safe_load(path.read_text()) or {}
        base = str(doc.pop("base", "cpu"))
        parent = _base_file(path, base)
        if parent is not None and parent.resolve() in _seen:
            raise ValueError(f"{path}: base {base!r} includes itself")
        cfg = preset(base) if parent is None else load_config(str(parent), _seen=(*_seen, path.resolve()))
        for k, v in _flatten(doc).items():
            cfg = override(cfg, k, v)
    else:
        cfg = preset(name_or_path)
    return apply_overrides(cfg, overrides)


def named_keys(name_or_path: str, overrides: list[str] | None = None) -> set[str]:
    """The dotted keys set explicitly by a YAML config file, the files it is based on and overrides.

    A preset sets none.
    """
    path = Path(name_or_path)
    keys: set[str] = set()
    if path.suffix in (".yaml", ".yml"):
        doc = yaml.safe_load(path.read_text()) or {}
        parent = _base_file(path, str(doc.pop("base", "cpu")))
        if parent is not None and parent.resolve() != path.resolve():
            keys |= named_keys(str(parent))
        keys |= set(_flatten(doc))
    return keys | {item.partition("=")[0].strip() for item in overrides or []}


def apply_overrides(cfg: TrainConfig, overrides: list[str] | None) -> TrainConfig:
    """``cfg`` with ``key=value`` strings applied in order."""
    for item in overrides or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"override {item!r} must look like key=value")
        cfg = override(cfg, key.strip(), value.strip())
    return cfg


LEGACY_RUN_PHYSICS_HZ = 120.0
"""The physics rate of run checkpoints saved before the config held ``env.physics`` (2026-12-15 to 2026-12-18)."""


def with_recorded_physics(config: dict) -> dict:
    """A saved run config (``checkpoint.json``'s) with ``env.physics`` filled in if it predates the field.

    Those runs simulated at ``LEGACY_RUN_PHYSICS_HZ`` with MuJoCo's default contacts; runs whose
    physics predates ``PhysicsConfig.solver`` solved with ``LEGACY_SOLVER``.
    """
    from pacer_plus_core.humanoid.mjcf import LEGACY_SOLVER, PhysicsConfig

    stored = config.get("env", {}).get("physics")
    if stored is not None:
        if "solver" in stored:
            return config
        physics = {**stored, "solver": LEGACY_SOLVER}
        return {**config, "env": {**config["env"], "physics": physics}}
    legacy = dataclasses.asdict(PhysicsConfig.legacy(LEGACY_RUN_PHYSICS_HZ))
    return {**config, "env": {**config.get("env", {}), "physics": legacy}}


def to_dict(cfg) -> dict:
    """Plain dict of a config (for the training record)."""
    return dataclasses.asdict(cfg)
