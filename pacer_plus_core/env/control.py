"""Low-level control shared by the training environment and the runtime.

PD targets from policy actions (residual around the planned reference, with velocity feed-forward),
the virtual-assistant pelvis wrench, and reference-state initialisation of a free-floating humanoid.
Everything is batched over pedestrians; the caller owns the MuJoCo data.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pacer_plus_core import rotations as rot

ASSIST_DUTY_BW = 0.05
"""A frame counts towards the assist's duty (its disclosed share of frames) when the assist force
exceeds this share of body weight."""


class AssistTally:
    """Running disclosure of the assist over many frames and pedestrians, in constant memory.

    ``add`` takes one or more frames' assist forces (N), body weights (N) and torques (N·m);
    ``figures`` gives the force's mean, 95th percentile (from 1 N bins), peak, mean share of body
    weight and duty, and the torque's mean and peak, under the keys of ``ASSIST_KEYS`` (the
    evaluation's rows, the runtime's summaries).
    """

    BINS = 5000

    def __init__(self) -> None:
        self.count = 0
        self.total = 0.0
        self.total_bw = 0.0
        self.busy = 0
        self.peak = 0.0
        self.torque_total = 0.0
        self.torque_peak = 0.0
        self.hist = np.zeros(self.BINS, dtype=np.int64)

    def add(self, force: np.ndarray, weight, torque: np.ndarray | None = None) -> None:
        """Frames: ``force (K,)`` assist force norms, ``weight`` body weights (N), ``torque (K,)`` norms (N·m)."""
        force = np.asarray(force, dtype=np.float64).reshape(-1)
        if not force.size:
            return
        self.count += force.size
        self.total += float(force.sum())
        self.total_bw += float((force / weight).sum())
        self.busy += int((force > ASSIST_DUTY_BW * np.asarray(weight)).sum())
        self.peak = max(self.peak, float(force.max()))
        np.add.at(self.hist, np.minimum(force.astype(np.int64), self.BINS - 1), 1)
        if torque is not None:
            torque = np.asarray(torque, dtype=np.float64).reshape(-1)
            self.torque_total += float(torque.sum())
            self.torque_peak = max(self.torque_peak, float(torque.max(initial=0.0)))

    def merge(self, other: AssistTally) -> None:
        """Add another tally's frames to this one (the runtime's processes, ``runtime.shards``)."""
        self.count += other.count
        self.total += other.total
        self.total_bw += other.total_bw
        self.busy += other.busy
        self.peak = max(self.peak, other.peak)
        self.torque_total += other.torque_total
        self.torque_peak = max(self.torque_peak, other.torque_peak)
        self.hist += other.hist

    def figures(self) -> dict[str, float | None]:
        """The ``ASSIST_KEYS`` figures (None before any frame)."""
        if not self.count:
            return dict.fromkeys(ASSIST_KEYS)
        p95 = float(np.searchsorted(np.cumsum(self.hist), 0.95 * self.count)) + 0.5
        return {"assist_force_n": round(self.total / self.count, 1),
                "assist_force_p95_n": round(min(p95, self.peak), 1), "assist_force_peak_n": round(self.peak, 1),
                "assist_force_bw": round(self.total_bw / self.count, 4),
                "assist_duty": round(self.busy / self.count, 4),
                "assist_torque_nm": round(self.torque_total / self.count, 1),
                "assist_torque_peak_nm": round(self.torque_peak, 1)}  # fmt: skip


ASSIST_KEYS = ("assist_force_n", "assist_force_p95_n", "assist_force_peak_n", "assist_force_bw", "assist_duty",
               "assist_torque_nm", "assist_torque_peak_nm")  # fmt: skip
"""The assist's disclosed figures: the pelvis force's mean, 95th percentile, peak (N), mean share of
body weight and duty (share of frames above ``ASSIST_DUTY_BW`` of body weight); the pelvis torque's
mean and peak (N·m, its upright drive included)."""


def kd_over_kp(model: mujoco.MjModel) -> np.ndarray:
    """Per actuator, the joint damping over the position gain (s): the feed-forward shift."""
    dof = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    return model.dof_damping[dof] / model.actuator_gainprm[:, 0]


def pd_targets(actions: np.ndarray, hinge: np.ndarray, hinge_vel: np.ndarray, ratio: np.ndarray,
               action_scale: float, residual: bool, feedforward: bool, lo: np.ndarray,
               hi: np.ndarray) -> np.ndarray:  # fmt: skip
    """Position-actuator targets ``(N, 69)``.

    Args:
        actions: policy actions in [-1, 1].
        hinge, hinge_vel: the reference angles and rates the step aims for (the next frame with
            ``feedforward``, else the current frame).
        ratio: ``kd_over_kp(model)``.
        residual: targets around the reference (``cpu``), else absolute (``paper``).
        feedforward: shift the target by ``kd / kp`` times the reference rate, so the damping-only PD
            (torque = kp (target - q) - kd q') acts as kp (q* - q) + kd (q*' - q').
        lo, hi: actuator control range.
    """
    base = 0.0
    if residual:
        base = hinge + ratio * hinge_vel if feedforward else hinge
    return np.clip(base + action_scale * actions, lo, hi)


def assist_wrench(scale, cfg, pos: np.ndarray, vel: np.ndarray, quat: np.ndarray, angvel: np.ndarray,
                  ref_pos: np.ndarray, ref_vel: np.ndarray, ref_rot: np.ndarray,
                  ref_angvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The virtual assistant's pelvis force and torque ``(N, 3)`` each (world frame).

    A PD toward the reference root (Yu, Turk & Liu 2018), gains and caps from ``cfg`` (an
    ``EnvConfig``) scaled by ``scale`` (a number, or ``(N, 1)`` per environment), raised by
    ``boosted_scale`` for a body about to fall. ``angvel`` is the pelvis's world angular velocity.
    """
    if cfg.assist_boost > 0.0:
        scale = boosted_scale(scale, cfg, pos, ref_pos, quat)
    force = scale * (cfg.assist_kp * (ref_pos - pos) + cfg.assist_kd * (ref_vel - vel))
    err = rot.quat_to_axis_angle(rot.quat_mul(ref_rot, rot.quat_conjugate(quat)))
    torque = scale * (cfg.assist_kp_rot * err + cfg.assist_kd_rot * (ref_angvel - angvel))
    fn = np.linalg.norm(force, axis=1, keepdims=True)
    tn = np.linalg.norm(torque, axis=1, keepdims=True)
    force *= np.minimum(1.0, scale * cfg.assist_max_force / np.maximum(fn, 1e-9))
    torque *= np.minimum(1.0, scale * cfg.assist_max_torque / np.maximum(tn, 1e-9))
    if cfg.assist_kp_up or cfg.assist_kd_up:
        torque += upright_torque(scale, cfg, quat, angvel)
    return force, torque


BOOST_RAMP_UP = 0.15
"""The boost grows from none to full as the pelvis's up-axis z falls this far below ``assist_boost_tilt``."""
BOOST_RAMP_SINK = 0.10
"""... or as the pelvis sinks this much further (m) below the reference's than ``assist_boost_sink``."""


def boosted_scale(scale, cfg, pos: np.ndarray, ref_pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """The assist's scale per body ``(N, 1)``: ``scale``, raised toward ``cfg.assist_boost`` near a fall.

    A body whose pelvis tips past ``assist_boost_tilt`` (its up axis's z; 0.9 is 26°) or sinks more
    than ``assist_boost_sink`` (m) below the reference pelvis is about to fall; the scale (gains and
    caps alike) rises with how far past either it is, reaching ``assist_boost`` ``BOOST_RAMP_UP`` /
    ``BOOST_RAMP_SINK`` further on, the way a game's balance drive stiffens when its character
    stumbles. Bodies at scale 0 (unassisted, released on impact) stay at 0.
    """
    scale = np.broadcast_to(np.asarray(scale, dtype=np.float64).reshape(-1, 1), (len(pos), 1))
    up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
    tilt = np.clip((cfg.assist_boost_tilt - up_z) / BOOST_RAMP_UP, 0.0, 1.0)
    sink = np.clip((ref_pos[:, 2] - pos[:, 2] - cfg.assist_boost_sink) / BOOST_RAMP_SINK, 0.0, 1.0)
    near = np.maximum(tilt, sink)[:, None]
    return np.where(scale > 0.0, scale + np.maximum(cfg.assist_boost - scale, 0.0) * near, 0.0)


def upright_torque(scale, cfg, quat: np.ndarray, angvel: np.ndarray) -> np.ndarray:
    """The assist's upright part ``(N, 3)``: roll and pitch of the pelvis toward the world vertical.

    ``kp_up · (up × z) − kd_up · ω_xy``, capped at ``max_up_torque`` (all at scale 1, times
    ``scale``). It ignores the reference's yaw and lean, so it never fights a turn or a step; it
    only resists tipping over, the way a game's balance drive holds a physical character up.
    """
    up = rot.quat_apply(quat, np.array([0.0, 0.0, 1.0]))  # the pelvis's up axis, world frame
    axis = np.stack([up[:, 1], -up[:, 0], np.zeros_like(up[:, 0])], axis=1)  # up × (0, 0, 1)
    spin = np.concatenate([angvel[:, :2], np.zeros_like(angvel[:, :1])], axis=1)
    torque = scale * (cfg.assist_kp_up * axis - cfg.assist_kd_up * spin)
    tn = np.linalg.norm(torque, axis=1, keepdims=True)
    return torque * np.minimum(1.0, scale * cfg.assist_max_up_torque / np.maximum(tn, 1e-9))


def reference_qpos_qvel(pool, frames: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Free-joint + hinge ``qpos (N, 76)`` and ``qvel (N, 75)`` of a ``ReferencePool`` at ``frames``."""
    f = frames
    qpos = np.concatenate([pool.body.pos[f, 0], pool.body.rot[f, 0], np.clip(pool.hinge[f], lo, hi)], 1)
    qvel = np.concatenate([pool.root_vel[f], pool.root_angvel_local[f], pool.hinge_vel[f]], 1)
    return qpos, qvel
