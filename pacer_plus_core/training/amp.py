"""Adversarial Motion Prior: transition features, motion-data samples, discriminator loss, replay.

A transition is two consecutive control frames, each described in its own root heading frame by:
root height, root rotation (6-D), root linear and angular velocity, the local rotation (6-D) of
every joint, and the hands' and feet's positions relative to the root — 163 values, 326 per
transition (after AMP/PACER+'s per-step features, with joint rotations in place of hinge angles).
The style reward is ``-log(max(1 - D, 1e-4))`` with D the discriminator's probability, as in
PACER+ (``amp_continuous.py::_calc_disc_rewards``).
"""

from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F  # noqa: N812

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.observations import BodyState
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.library import library_clips
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.policy.networks import Discriminator

KEY_BODIES = tuple(cv.BODY_INDEX[n] for n in ("L_Hand", "R_Hand", "L_Ankle", "R_Ankle"))
FRAME_DIM = 1 + 6 + 3 + 3 + 23 * 6 + 12
TRANSITION_DIM = 2 * FRAME_DIM


def frame_features(s: BodyState, ground: np.ndarray | None = None) -> np.ndarray:
    """``(N, 163)`` per-frame AMP features."""
    n = s.pos.shape[0]
    root_q = s.rot[:, 0]
    inv = rot.heading_quat_inv(root_q)
    height = s.pos[:, 0, 2] - (0.0 if ground is None else ground)
    local_root = rot.quat_to_sixd(rot.quat_mul(inv, root_q))
    v = rot.quat_apply(inv, s.vel[:, 0])
    w = rot.quat_apply(inv, s.angvel[:, 0])
    parents = list(cv.PARENTS[1:])
    joints = rot.quat_to_sixd(rot.quat_mul(rot.quat_conjugate(s.rot[:, parents]), s.rot[:, 1:]))
    keys = rot.quat_apply(inv[:, None], s.pos[:, list(KEY_BODIES)] - s.pos[:, :1])
    return np.concatenate([height[:, None], local_root, v, w, joints.reshape(n, -1), keys.reshape(n, -1)], axis=1)


def transition_features(prev: BodyState, cur: BodyState, ground: np.ndarray | None = None) -> np.ndarray:
    """``(N, 326)`` features of the transitions prev → cur."""
    return np.concatenate([frame_features(prev, ground), frame_features(cur, ground)], axis=1)


def demo_transitions(clips: list[mc.MotionClip]) -> np.ndarray:
    """Every consecutive-frame transition of the clips (and their mirrors), ``(M, 326)`` float32."""
    out = []
    for c in clips:
        for clip in (c, mc.mirror(c)):
            pos, grot = forward_kinematics(clip.local_rot, clip.root_pos)
            vel = mc.linear_velocity(pos, clip.fps)
            ang = mc.angular_velocity(grot, clip.fps)
            prev = BodyState(pos[:-1], grot[:-1], vel[1:], ang[1:])  # velocities as the env sees them
            cur = BodyState(pos[1:], grot[1:], vel[1:], ang[1:])
            out.append(transition_features(prev, cur))
    return np.concatenate(out).astype(np.float32)


def discriminator_loss(
    disc: torch.nn.Module, demo: torch.Tensor, agent: torch.Tensor, gp_weight: float = 5.0, logit_reg: float = 0.01
) -> dict[str, torch.Tensor]:
    """BCE (demo = 1, agent = 0) + gradient penalty on demo samples + logit regularisation."""
    demo = demo.clone().requires_grad_(True)
    d_demo, d_agent = disc(demo), disc(agent)
    bce = F.binary_cross_entropy_with_logits(d_demo, torch.ones_like(d_demo)) + F.binary_cross_entropy_with_logits(
        d_agent, torch.zeros_like(d_agent)
    )
    grad = torch.autograd.grad(d_demo.sum(), demo, create_graph=True)[0]
    gp = (grad**2).sum(-1).mean()
    last = [m for m in disc.modules() if isinstance(m, torch.nn.Linear)][-1]
    reg = (last.weight**2).sum()
    return {"loss": bce + gp_weight * gp + logit_reg * reg, "bce": bce, "grad_penalty": gp,
            "demo_acc": (d_demo > 0).float().mean(), "agent_acc": (d_agent < 0).float().mean()}  # fmt: skip


@torch.no_grad()
def style_reward(disc: torch.nn.Module, features: torch.Tensor) -> torch.Tensor:
    """``-log(max(1 - D, 1e-4))`` per transition."""
    prob = torch.sigmoid(disc(features))
    return -torch.log(torch.clamp(1 - prob, min=1e-4))


class ReplayBuffer:
    """Ring buffer of the policy's past transitions (negatives for the discriminator)."""

    def __init__(self, capacity: int, dim: int, seed: int = 0) -> None:
        self.data = np.zeros((capacity, dim), dtype=np.float32)
        self.size = 0
        self.head = 0
        self.rng = np.random.default_rng(seed)

    def add(self, x: np.ndarray) -> None:
        """Insert rows, overwriting the oldest."""
        n = len(x)
        idx = (self.head + np.arange(n)) % len(self.data)
        self.data[idx] = x
        self.head = int((self.head + n) % len(self.data))
        self.size = min(self.size + n, len(self.data))

    def sample(self, n: int) -> np.ndarray:
        """``n`` random stored rows."""
        return self.data[self.rng.integers(self.size, size=n)]


class Style:
    """The AMP side of training: the discriminator, its optimiser, replay buffer and demonstrations.

    ``reward`` is the environment's ``amp_reward_fn`` (it keeps each step's agent transitions);
    ``update`` trains the discriminator on them once per iteration (``ppo.disc_*``).
    """

    def __init__(self, p, seed: int, terrain) -> None:
        self.p = p
        self.terrain = terrain
        self.demo = demo_transitions(library_clips("locomotion"))
        self.disc = Discriminator(TRANSITION_DIM, p.disc_hidden)
        self.disc.norm.update(torch.from_numpy(self.demo))
        self.opt = torch.optim.Adam(self.disc.net.parameters(), lr=p.disc_lr)
        self.replay = ReplayBuffer(p.replay_size, TRANSITION_DIM, seed=seed)
        self._buffer: list[np.ndarray] = []

    def reward(self, prev: BodyState, cur: BodyState) -> np.ndarray:
        """The style reward of one step's transitions (kept for the next ``update``)."""
        ground = self.terrain.height_at(cur.pos[:, 0, :2])
        feats = transition_features(prev, cur, ground).astype(np.float32)
        self._buffer.append(feats)
        return style_reward(self.disc, torch.from_numpy(feats)).numpy()

    def update(self, rng: np.random.Generator) -> dict[str, float]:
        """``disc_steps`` discriminator steps: half this iteration's transitions, half the replay."""
        p = self.p
        agent_now = np.concatenate(self._buffer)
        self._buffer.clear()
        stats: dict[str, float] = {}
        for _ in range(p.disc_steps):
            half = p.disc_batch // 2
            agent = np.concatenate([agent_now[rng.integers(len(agent_now), size=half)],
                                    self.replay.sample(half) if self.replay.size else
                                    agent_now[rng.integers(len(agent_now), size=half)]])  # fmt: skip
            demo = self.demo[rng.integers(len(self.demo), size=p.disc_batch)]
            out = discriminator_loss(self.disc, torch.from_numpy(demo), torch.from_numpy(agent), p.gp_weight)
            self.opt.zero_grad()
            out["loss"].backward()
            self.opt.step()
            stats = {f"amp/{k}": float(v.detach()) for k, v in out.items()}
        self.replay.add(agent_now)
        return stats
