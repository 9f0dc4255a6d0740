"""Loading and running a trained policy file (``policy.safetensors``: fp16 actor + normaliser)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from safetensors import SafetensorError, safe_open

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.layout import observation_layout, observation_size
from pacer_plus_core.humanoid.mjcf import LEGACY_SOLVER, PhysicsConfig
from pacer_plus_core.policy.actor import Actor, actor_shapes

SHIPPED_POLICY = Path(__file__).resolve().parent / "data" / "pedestrian.safetensors"
"""The shipped policy file (``demo``, ``run``, ``eval``, the ROS node and the SUMO bridge load it by default)."""

LEGACY_PHYSICS_HZ = 60.0
"""The physics rate of policy files written before they recorded theirs."""


def physics_hz() -> float:
    """The default physics rate of this code (Hz); a policy file runs at its own (``Policy.physics``)."""
    return 1.0 / cv.PHYSICS_DT


def _config_physics(env: dict) -> PhysicsConfig | None:
    """The ``PhysicsConfig`` in a stored environment config, None if it predates the field."""
    stored = env.get("physics")
    if stored is None:
        return None
    return PhysicsConfig(substeps=int(stored["substeps"]), contact_timeconst=float(stored["contact_timeconst"]),
                         refsafe=bool(stored["refsafe"]), solver=str(stored.get("solver", LEGACY_SOLVER)))  # fmt: skip


def save_policy(model_state: dict, config: dict, samples: int, path: str | Path,
                git_revision: str | None = None) -> Path:  # fmt: skip
    """Write the shippable policy file: the actor, its log std and normaliser in fp16 (no critic).

    Args:
        model_state: an ``ActorCritic`` state dict.
        config: the training configuration (``training.config.to_dict``), stored as metadata.
        samples: environment steps trained.
        path: the ``.safetensors`` file to write.
        git_revision: the code revision, recorded when known.
    """
    import torch
    from safetensors.torch import save_file

    from pacer_plus_core.policy.networks import fold_side

    embed = int(config.get("ppo", {}).get("height_map_embed") or 0)
    keep = {k: v for k, v in fold_side(model_state, embed).items() if not k.startswith("critic")}
    tensors = {k: (v.half() if v.dtype == torch.float32 else v).contiguous() for k, v in keep.items()}
    physics = _config_physics(config.get("env", {})) or PhysicsConfig()
    meta = {"config": json.dumps(config, default=str), "samples": str(samples), "physics_hz": f"{physics.hz:g}"}
    if git_revision:
        meta["git_revision"] = git_revision
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_file(tensors, str(path), metadata=meta)
    return path


def restamp_policy(path: str | Path, out: str | Path, **assist) -> Path:
    """Copy a policy file with other assist settings recorded (``ASSIST_GAINS`` fields and ``assist``).

    The network is untouched; what changes is the assist it runs with by default. The changes are
    recorded in the metadata (``restamped``: field -> [old, new]) so a file says what it was trained
    with and what it runs with.
    """
    from safetensors.numpy import save_file

    unknown = set(assist) - {"assist", *ASSIST_GAINS}
    if unknown:
        raise ValueError(f"not assist settings: {', '.join(sorted(unknown))}")
    with safe_open(str(path), framework="np") as f:
        meta = dict(f.metadata() or {})
        tensors = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118
    config = json.loads(meta["config"])
    stamped = json.loads(meta.get("restamped", "{}"))
    for k, v in assist.items():
        stamped[k] = [stamped.get(k, [config["env"].get(k)])[0], float(v)]
        config["env"][k] = float(v)
    meta["config"], meta["restamped"] = json.dumps(config), json.dumps(stamped)
    save_file(tensors, str(out), metadata=meta)
    return Path(out)


def check_assist(scale: float, name: str = "assist") -> float:
    """A virtual-assistant scale to run a policy with, as a float; ``name`` is what the error calls it.

    Raises:
        ValueError: a scale outside 0-1.
    """
    if not 0.0 <= scale <= 1.0:
        raise ValueError(f"{name} must be within 0-1, got {scale}")
    return float(scale)


ASSIST_GAINS = ("assist_kp", "assist_kd", "assist_kp_rot", "assist_kd_rot", "assist_max_force", "assist_max_torque",
                "assist_kp_up", "assist_kd_up", "assist_max_up_torque", "assist_boost", "assist_boost_tilt",
                "assist_boost_sink")
"""``EnvConfig`` fields that shape the virtual assistant; a policy is assisted (``--assist``) with its own."""


class PolicyError(ValueError):
    """A missing, tampered or incompatible policy file."""


class Policy:
    """Deterministic actor: raw observations ``(N, D)`` → actions ``(N, 69)``.

    Attributes:
        config: the training configuration stored in the file.
        samples: environment steps it was trained for.
    """

    def __init__(self, path: str | Path) -> None:
        try:
            self._load(Path(path))
        except PolicyError:
            raise
        except (KeyError, TypeError, ValueError, AttributeError, IndexError, RuntimeError) as exc:
            # metadata that lies (a field missing or of the wrong type, sizes that do not match)
            text = " ".join(str(exc).split())[:200]
            raise PolicyError(f"{path}: its metadata does not describe a policy this code runs "
                              f"({type(exc).__name__}: {text})") from None  # fmt: skip

    def _load(self, path: Path) -> None:
        self.path = path
        if not path.is_file():
            raise PolicyError(f"{path}: no such policy file")
        try:
            with safe_open(str(path), framework="np") as f:
                meta = f.metadata() or {}
                tensors = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118
            self.config = json.loads(meta["config"])
        except (SafetensorError, OSError, KeyError, ValueError, TypeError) as exc:
            raise PolicyError(f"{path}: unreadable policy file ({exc})") from None
        ppo, env = self.config["ppo"], self.config["env"]
        with_prior = bool(env["with_prior"])
        preview = tuple(int(k) for k in env.get("ref_preview", ()))  # files before 2026-12-18: none
        k = len(preview)
        block = observation_layout(with_prior, k)["height_map"].slice if ppo.get("height_map_embed") else None
        shapes = actor_shapes(observation_size(with_prior, k), 69, tuple(int(h) for h in ppo["actor_hidden"]), block,
                              int(ppo.get("height_map_embed") or 32))  # fmt: skip
        bad = [k for k, shape in shapes.items() if k not in tensors or tuple(tensors[k].shape) != shape]
        if bad:
            raise PolicyError(f"{path}: tensors missing or mis-shaped for this code: {bad[:4]}")
        broken = [k for k in shapes if not np.isfinite(tensors[k]).all()]
        if broken:
            raise PolicyError(f"{path}: tensors hold NaN or infinite values: {broken[:4]}")
        self.actor = Actor({k: tensors[k] for k in shapes}, block)
        """The deterministic actor (numpy; ``policy.actor``)."""
        self.obs_dim = self.actor.obs_dim
        """Observation width the policy takes."""
        self.samples = int(meta.get("samples", 0))
        self.with_prior = with_prior
        self.ref_preview = preview
        """Frames ahead of the observed reference preview (``EnvConfig.ref_preview``; empty: none)."""
        self.residual = bool(env["residual_actions"])
        self.action_scale = float(env["action_scale"])
        self.feedforward = bool(env.get("feedforward", False))  # files before the feed-forward change
        self.goal_lookahead = int(env.get("goal_lookahead", 0))  # files before the option: current frame
        self.assist = float(env.get("assist", 0.0))
        """Virtual-assistant scale the policy was trained with at export (0: unassisted physics)."""
        self.assist_gains = {k: float(env[k]) for k in ASSIST_GAINS if k in env}
        """The assist's gains and caps at scale 1 as trained (the ``EnvConfig`` defaults where absent)."""
        try:
            self.physics_hz = float(meta.get("physics_hz", LEGACY_PHYSICS_HZ))
            self.physics = _config_physics(env) or PhysicsConfig.legacy(self.physics_hz)
        except (ValueError, KeyError, TypeError) as exc:
            raise PolicyError(f"{path}: unreadable physics settings ({exc})") from None
        """Physics the policy was trained with and is run with (files before 2026-12-18 recorded only
        the rate ``physics_hz``: they ran with MuJoCo's default contacts)."""

    @property
    def assist_boost(self) -> float:
        """The assist's scale for a body about to fall (0: no boost; ``env.control.boosted_scale``)."""
        return float(self.assist_gains.get("assist_boost", 0.0))

    def env_overrides(self) -> dict:
        """The ``EnvConfig`` fields a runner must match to run this policy as trained."""
        return {"with_prior": self.with_prior, "residual_actions": self.residual, "action_scale": self.action_scale,
                "feedforward": self.feedforward, "goal_lookahead": self.goal_lookahead, "ref_preview": self.ref_preview,
                "physics": self.physics,
                "assist": self.assist, **self.assist_gains}  # fmt: skip

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions for raw observations."""
        return self.actor(obs)
