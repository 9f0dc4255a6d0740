"""Rewards as a named dict of terms, and terminations (PACER+ definitions, weights configurable)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.observations import BodyState


@dataclass(frozen=True)
class RewardConfig:
    """Reward weights and scales.

    Attributes:
        traj_scale: r_traj = exp(-traj_scale * |Δxy|) (paper: 2).
        k_pos, k_rot, k_vel, k_angvel: imitation scales on masked bodies (paper: 100, 10, 0.1, 0.1).
        w_pos, w_rot, w_vel, w_angvel: their weights inside r_motion (PHC: 0.5, 0.3, 0.1, 0.1).
        k_prior: scale of the planner-prior position term.
        w_traj, w_motion, w_prior, w_amp: weights of the terms in the total (paper: 0.5 task where
            task = r_traj + r_motion, 0.5 AMP, no prior).
        energy_coef: weight of the mean |torque x joint speed| penalty.
        smooth_coef: weight of the mean squared action change penalty.
        assist_coef: weight of the assist penalty ``assist`` = −(|force| / body weight + |torque| /
            (body weight · 1 m)) of the virtual assistant's pelvis wrench, so that a policy trained
            under the assist learns to need as little of it as it can (0: off).
    """

    traj_scale: float = 2.0
    k_pos: float = 100.0
    k_rot: float = 10.0
    k_vel: float = 0.1
    k_angvel: float = 0.1
    w_pos: float = 0.5
    w_rot: float = 0.3
    w_vel: float = 0.1
    w_angvel: float = 0.1
    k_prior: float = 20.0
    w_traj: float = 0.4
    w_motion: float = 0.4
    w_prior: float = 0.2
    w_amp: float = 0.0
    energy_coef: float = 1e-4
    smooth_coef: float = 0.02
    assist_coef: float = 0.0


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean over masked bodies ``(N,)``; 0 where nothing is masked."""
    count = mask.sum(axis=1)
    return np.where(count > 0, (values * mask).sum(axis=1) / np.maximum(count, 1), 0.0)


def reward_terms(
    sim: BodyState,
    ref: BodyState,
    prior: BodyState,
    mask: np.ndarray,
    traj_now: np.ndarray,
    actions: np.ndarray,
    prev_actions: np.ndarray,
    power: np.ndarray,
    cfg: RewardConfig,
    amp: np.ndarray | None = None,
    assist_bw: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Every reward term ``(N,)`` by name, plus ``total``.

    Masked-out bodies contribute nothing: the imitation terms average over masked bodies only,
    and with no body masked ``motion`` equals 1 (nothing to track) so the total stays comparable.
    ``assist_bw`` is the assist wrench as a share of body weight (force / W + torque / (W · 1 m)),
    penalised with ``cfg.assist_coef``.
    """
    m = mask.astype(np.float64)
    dp = np.sum((ref.pos - sim.pos) ** 2, axis=-1)
    ang = rot.quat_angle(ref.rot, sim.rot) ** 2
    dv = np.sum((ref.vel - sim.vel) ** 2, axis=-1)
    dw = np.sum((ref.angvel - sim.angvel) ** 2, axis=-1)
    terms = {
        "traj": np.exp(-cfg.traj_scale * np.linalg.norm(sim.pos[:, 0, :2] - traj_now, axis=-1)),
        "jpos": np.exp(-cfg.k_pos * _masked_mean(dp, m)),
        "jrot": np.exp(-cfg.k_rot * _masked_mean(ang, m)),
        "jvel": np.exp(-cfg.k_vel * _masked_mean(dv, m)),
        "javel": np.exp(-cfg.k_angvel * _masked_mean(dw, m)),
        "prior": np.exp(-cfg.k_prior * np.mean(np.sum((prior.pos - sim.pos) ** 2, axis=-1), axis=1)),
        "energy": -cfg.energy_coef * power,
        "smooth": -cfg.smooth_coef * np.mean((actions - prev_actions) ** 2, axis=1),
        "amp": np.zeros(len(mask)) if amp is None else amp,
    }
    motion = cfg.w_pos * terms["jpos"] + cfg.w_rot * terms["jrot"] + cfg.w_vel * terms["jvel"]
    motion = motion + cfg.w_angvel * terms["javel"]
    total_w = cfg.w_pos + cfg.w_rot + cfg.w_vel + cfg.w_angvel
    terms["motion"] = np.where(m.sum(axis=1) > 0, motion / total_w, 1.0)
    terms["total"] = (cfg.w_traj * terms["traj"] + cfg.w_motion * terms["motion"] + cfg.w_prior * terms["prior"]
                      + cfg.w_amp * terms["amp"] + terms["energy"] + terms["smooth"])  # fmt: skip
    if cfg.assist_coef and assist_bw is not None:
        terms["assist"] = -cfg.assist_coef * assist_bw
        terms["total"] = terms["total"] + terms["assist"]
    return terms


class Termination(enum.IntEnum):
    """Why an episode ended (0: it did not)."""

    NONE = 0
    TRAJECTORY = 1  # root too far from the trajectory
    TRACKING = 2  # a masked body too far from the reference
    FALL = 3  # a non-foot body near the ground, or the pelvis too low
    TIMEOUT = 4  # episode length reached (truncation, not failure)


@dataclass(frozen=True)
class TerminationConfig:
    """Thresholds (paper: 0.5 m trajectory deviation, 0.3 m tracked-joint error).

    Attributes:
        max_traj_error: metres.
        max_joint_error: metres, on masked bodies.
        fall_height: a non-foot body (pelvis, spine, head, hands, elbows, knees) this close to the
            ground counts as a fall (m).
        min_pelvis_height: pelvis height above the ground below which the pedestrian has fallen.
        episode_steps: control steps before a time-out.
    """

    max_traj_error: float = 0.5
    max_joint_error: float = 0.3
    fall_height: float = 0.12
    min_pelvis_height: float = 0.45
    episode_steps: int = 300


FALL_BODIES = tuple(cv.BODY_INDEX[n] for n in ("Pelvis", "Torso", "Spine", "Chest", "Neck", "Head", "L_Elbow",
                                               "R_Elbow", "L_Wrist", "R_Wrist", "L_Hand", "R_Hand", "L_Knee",
                                               "R_Knee"))  # fmt: skip


def terminations(
    sim: BodyState,
    ref: BodyState,
    mask: np.ndarray,
    traj_now: np.ndarray,
    ground: np.ndarray,
    steps: np.ndarray,
    cfg: TerminationConfig,
) -> np.ndarray:
    """``(N,)`` ``Termination`` codes; failures take precedence over the time-out.

    Args:
        ground: ``(N, 24)`` terrain height under each body.
        steps: ``(N,)`` control steps taken in the episode.
    """
    code = np.zeros(len(mask), dtype=np.int64)
    code[steps >= cfg.episode_steps] = Termination.TIMEOUT
    joint_err = np.linalg.norm(ref.pos - sim.pos, axis=-1)
    tracking = np.any(mask & (joint_err > cfg.max_joint_error), axis=1)
    code[tracking] = Termination.TRACKING
    code[np.linalg.norm(sim.pos[:, 0, :2] - traj_now, axis=-1) > cfg.max_traj_error] = Termination.TRAJECTORY
    code[fallen(sim.pos[..., 2] - ground, cfg)] = Termination.FALL
    return code


def fallen(height: np.ndarray, cfg: TerminationConfig) -> np.ndarray:
    """``(N,)`` whether each body is down: ``height (N, 24)`` of each body above the ground.

    The training termination's fall test, and the runtime's (``runtime.Simulation``).
    """
    return np.any(height[:, list(FALL_BODIES)] < cfg.fall_height, axis=1) | (height[:, 0] < cfg.min_pelvis_height)
