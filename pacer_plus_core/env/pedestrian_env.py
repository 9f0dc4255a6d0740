"""The batched pedestrian environment: N humanoids in MuJoCo tracking planned references.

Interface (vectorised, like rsl_rl's ``VecEnv``): ``reset() -> obs (N, D)``;
``step(actions (N, 69)) -> StepResult`` with observations, the reward dict, ``terminated`` (a
failure), ``truncated`` (time-out), the termination ``reason`` and, for finished environments, the
observation before their automatic reset (``final_obs``, for bootstrapping time-outs).

Each pedestrian is its own simulation of one shared model (``mujoco.batch.Batch``, MuJoCo's
threads release the GIL), PD control at 30 Hz with ``EnvConfig.physics.substeps`` physics substeps
(240 Hz by default).

**Assist.** An optional *virtual assistant* (Yu, Turk & Liu, SIGGRAPH 2018, "Learning symmetric and
low-energy locomotion"): a PD wrench on the pelvis pulling it toward the reference root, scaled by
``assist`` in [0, 1] (``assist_scale`` at run time) and capped. Training starts with it on and lowers
it as the policy becomes able to balance; ``assist = 0`` is unassisted physics. The wrench applied is
reported per step (``assist_force``) so that no number hides it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco.batch import Batch

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env import control
from pacer_plus_core.env.observations import BodyState, compute_observations, previous_poses
from pacer_plus_core.env.references import ReferencePool, build_pool
from pacer_plus_core.env.rewards import (
    RewardConfig,
    Termination,
    TerminationConfig,
    reward_terms,
    terminations,
)
from pacer_plus_core.env.sampling import MaskSampler
from pacer_plus_core.env.scene import scene_model
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.humanoid.mjcf import PhysicsConfig
from pacer_plus_core.planner import PlannerConfig
from pacer_plus_core.terrain import Terrain, TerrainKind, make_terrain
from pacer_plus_core.trajectory import SamplerConfig


@dataclass(frozen=True)
class EnvConfig:
    """Environment settings.

    Attributes:
        num_envs: pedestrians simulated in parallel.
        terrain: terrain family (``mixed`` for training).
        terrain_seed: seed of the terrain.
        terrain_size: side of the terrain (of each tile for ``mixed``), m; pool paths stay on it.
        seed: seed of everything else (plans, resets, masks).
        pool_plans: planned references in the pool; ``pool_seconds`` their length.
        pool_content_prob: share of the pool's plans with a gesture composited in.
        pool_repath: share of the pool's plans that switch to a new path part-way, as a runtime
            pedestrian does when it gets one (``references.build_pool``): a fresh plan from where the
            reference stands, blended in from it, that ends standing (0: none).
        sampler: the random paths the pool's plans follow (its ``duration`` is ``pool_seconds``);
            e.g. straight paths at one speed for a first curriculum stage.
        pool_planner: planner settings of the pool's plans (``planner.PlannerConfig``), e.g.
            ``max_yaw_rate`` for slower turns; the suite and the runtime plan with the defaults.
        residual_actions: PD target = reference hinge angles + ``action_scale`` · action (CPU
            config); otherwise ``action_scale`` · action (paper config).
        action_scale: radians per unit action.
        with_prior: include the planner-prior observation block.
        threads: MuJoCo threads.
        physics: physics rate and contact stiffness (``humanoid.mjcf.PhysicsConfig``); part of a
            policy file, which is run with the physics it was trained with.
        feedforward: residual actions around the *next* reference frame with velocity
            feed-forward (``control.pd_targets``) instead of around the current frame's angles.
        goal_lookahead: the motion goal observed is the reference this many frames ahead (1: the frame
            the step aims for, as PHC observes it; 0: the current frame, the first policies).
        ref_preview: frames ahead at which the planner reference's pelvis and ankles are observed
            (the ``preview`` block, ``env/layout.py``), e.g. ``(5, 10, 15, 20)``: where the reference
            will step in the next 0.7 s, the look-ahead a predictive search needed to get through
            corners (training/lab/LOG.md, 2026-12-18). Empty: no preview (every policy before 2026-12-18).
        assist: initial virtual-assistant scale (0 = off; see the module docstring).
        assist_kp, assist_kd: pelvis position gains at scale 1 (N/m, N·s/m).
        assist_kp_rot, assist_kd_rot: pelvis orientation gains at scale 1 (N·m/rad, N·m·s/rad).
        assist_max_force, assist_max_torque: caps at scale 1 (N, N·m).
        assist_kp_up, assist_kd_up, assist_max_up_torque: the assist's upright torque at scale 1
            (N·m per unit of sin(tilt), N·m·s/rad, cap N·m): roll and pitch only, toward the world
            vertical whatever the reference does, the drive that keeps a body from tipping over in
            a turn on the spot (0: none; ``control.assist_wrench``).
        assist_boost: the assist's scale for a body about to fall (0: no boost); see
            ``control.boosted_scale``, with ``assist_boost_tilt`` (pelvis up-axis z) and
            ``assist_boost_sink`` (m below the reference pelvis) where the boost starts.
        push_rate: random horizontal pushes on the pelvis per second per pedestrian (training-time
            perturbation to learn recovery steps; 0: none). Not part of a policy file, so the
            evaluation and the runtime never push.
        push_force: range of a push's force (N), drawn uniformly; ``push_seconds`` its duration.
    """

    num_envs: int = 64
    terrain: TerrainKind = TerrainKind.MIXED
    terrain_seed: int = 0
    terrain_size: float = 20.0
    seed: int = 0
    pool_plans: int = 16
    pool_seconds: float = 20.0
    pool_content_prob: float = 0.5
    pool_repath: float = 0.0
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    pool_planner: PlannerConfig = field(default_factory=PlannerConfig)
    residual_actions: bool = True
    action_scale: float = 0.5
    with_prior: bool = True
    threads: int = 2
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    feedforward: bool = True
    goal_lookahead: int = 0
    ref_preview: tuple[int, ...] = ()
    assist: float = 0.0
    assist_kp: float = 2000.0
    assist_kd: float = 300.0
    assist_kp_rot: float = 600.0
    assist_kd_rot: float = 60.0
    assist_max_force: float = 700.0
    assist_max_torque: float = 300.0
    assist_kp_up: float = 0.0
    assist_kd_up: float = 0.0
    assist_max_up_torque: float = 0.0
    assist_boost: float = 0.0
    assist_boost_tilt: float = 0.9
    assist_boost_sink: float = 0.1
    push_rate: float = 0.0
    push_force: tuple[float, float] = (50.0, 150.0)
    push_seconds: float = 0.2
    reward: RewardConfig = field(default_factory=RewardConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)
    masks: MaskSampler = field(default_factory=MaskSampler)
    body: BodyParams = field(default_factory=BodyParams)


@dataclass(frozen=True)
class StepResult:
    """What one control step returns (arrays over environments)."""

    obs: np.ndarray
    rewards: dict[str, np.ndarray]
    terminated: np.ndarray
    truncated: np.ndarray
    reason: np.ndarray
    final_obs: np.ndarray | None


class PedestrianEnv:
    """N pedestrians; see the module docstring for the interface."""

    def __init__(self, config: EnvConfig = EnvConfig(), pool: ReferencePool | None = None,
                 terrain: Terrain | None = None) -> None:  # fmt: skip
        self.config = config
        self.terrain = terrain or make_terrain(config.terrain, seed=config.terrain_seed, size=config.terrain_size)
        self.spec = design_body(config.body)
        self.model = scene_model(self.spec, self.terrain, physics=config.physics)
        self.pool = pool or build_pool(self.terrain, config.pool_plans, config.pool_seconds, seed=config.seed,
                                       content_prob=config.pool_content_prob,
                                       sampler=dataclasses.replace(config.sampler, duration=config.pool_seconds),
                                       planner=config.pool_planner, repath_prob=config.pool_repath)  # fmt: skip
        n = config.num_envs
        self.batch = Batch(self.model, n, nthread=config.threads, persistent=True)
        self._qpos, self._qvel, self._ctrl = (self.batch.bind(k) for k in ("qpos", "qvel", "ctrl"))
        self._xpos, self._xquat = self.batch.bind("xpos"), self.batch.bind("xquat")
        self._force = self.batch.bind("actuator_force")
        self._xfrc = self.batch.bind("xfrc_applied")
        self._kd_over_kp = control.kd_over_kp(self.model)
        self.assist_scale = float(config.assist)
        """Current virtual-assistant scale (the trainer's curriculum lowers it)."""
        self.assist_force = np.zeros(n)
        """Norm of the assist force applied in the last step per environment (N)."""
        self.assist_torque = np.zeros(n)
        """Norm of the assist torque applied in the last step per environment (N·m)."""
        self.weight = self.spec.total_mass * -cv.GRAVITY[2]
        """Body weight (N): the unit of the assist's disclosed share."""
        self.push = np.zeros((n, 3))
        """The random push on each pelvis this step (N, world frame; ``push_rate``)."""
        self.push_left = np.zeros(n, dtype=np.int64)
        self._lo, self._hi = self.model.actuator_ctrlrange[:, 0].copy(), self.model.actuator_ctrlrange[:, 1].copy()
        self.rng = np.random.default_rng(config.seed)
        self.frame = np.zeros(n, dtype=np.int64)  # global pool frame of each env
        self.steps = np.zeros(n, dtype=np.int64)
        self.mask = np.zeros((n, cv.NUM_BODIES), dtype=bool)
        self.mask_switch = np.zeros(n, dtype=np.int64)
        self.prev_actions = np.zeros((n, cv.NUM_DOF))
        self._prev_pos = np.zeros((n, cv.NUM_BODIES, 3))
        self._prev_rot = np.zeros((n, cv.NUM_BODIES, 4))
        self.timing = {"physics": 0.0, "observations": 0.0, "rewards": 0.0, "resets": 0.0}
        self.amp_reward_fn: Callable[[BodyState, BodyState], np.ndarray] | None = None
        """AMP style-reward hook: ``(previous, current) body states -> (N,)`` reward, set by the
        trainer when it has a discriminator; weighted by ``RewardConfig.w_amp``."""

    @property
    def num_envs(self) -> int:
        """N."""
        return self.config.num_envs

    # -- state ---------------------------------------------------------------------------------
    def body_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions ``(N, 24, 3)`` and rotations ``(N, 24, 4)`` (w first) of the bodies, copies."""
        return self._xpos[:, 1:].copy(), self._xquat[:, 1:].copy()

    def _sim_state(self, ids: np.ndarray | slice = slice(None)) -> BodyState:
        pos, quat = self._xpos[ids, 1:].copy(), self._xquat[ids, 1:].copy()
        dt = cv.CONTROL_DT
        vel = (pos - self._prev_pos[ids]) / dt
        angvel = rot.angular_velocity(self._prev_rot[ids], quat, dt)
        return BodyState(pos, quat, vel, angvel)

    def _effective_mask(self, ids: np.ndarray | slice = slice(None)) -> np.ndarray:
        return self.mask[ids] | self.pool.content_mask[self.frame[ids]]

    def _observe(self, sim: BodyState, ids: np.ndarray | slice = slice(None)) -> np.ndarray:
        frames = self.frame[ids]
        goal = self.pool.ahead(frames, self.config.goal_lookahead)
        ref = self.pool.state(goal)
        prior = ref if self.config.with_prior else None
        preview = self.pool.preview(frames, self.config.ref_preview) if self.config.ref_preview else None
        return compute_observations(sim, ref, self._effective_mask(ids), self.pool.traj_future[frames],
                                    self.terrain, prior, preview)  # fmt: skip

    # -- resets --------------------------------------------------------------------------------
    def _reset_ids(self, ids: np.ndarray, frames: np.ndarray | None = None) -> None:
        t0 = time.perf_counter()
        cfg = self.config
        pool = self.pool
        if frames is None:  # reference-state initialisation anywhere in a random plan
            plans = self.rng.integers(pool.num_plans, size=len(ids))
            frames = pool.starts[plans] + (self.rng.random(len(ids)) * self._start_span(plans)).astype(np.int64)
        self.frame[ids] = frames
        f = self.frame[ids]
        qpos, qvel = control.reference_qpos_qvel(pool, f, self._lo, self._hi)
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._qpos[ids] = qpos
        self._qvel[ids] = qvel
        self._ctrl[ids] = np.clip(pool.hinge[f], self._lo, self._hi)
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        # finite-difference velocities start from the reference's
        self._prev_pos[ids], self._prev_rot[ids] = previous_poses(self._xpos[ids, 1:], self._xquat[ids, 1:],
                                                                  pool.body.vel[f], pool.body.angvel[f])  # fmt: skip
        self.steps[ids] = 0
        self.mask[ids] = cfg.masks.draw(self.rng, len(ids))
        self.mask_switch[ids] = cfg.masks.next_switch(self.rng, len(ids))
        self.prev_actions[ids] = 0.0
        self.push[ids] = 0.0
        self.push_left[ids] = 0
        self.timing["resets"] += time.perf_counter() - t0

    def _start_span(self, plans: np.ndarray) -> np.ndarray:
        """How many first frames of each plan a random start may take (a whole episode left after it)."""
        pool = self.pool
        return np.maximum(pool.starts[plans + 1] - pool.starts[plans] - self.config.termination.episode_steps - 2, 1)

    def reset(self, frames: np.ndarray | None = None) -> np.ndarray:
        """Reset every environment (reference-state initialisation); returns observations.

        Args:
            frames: optional pool frame per environment to start from (evaluation starts each case
                at its first frame); random otherwise.
        """
        self._reset_ids(np.arange(self.num_envs), None if frames is None else np.asarray(frames, dtype=np.int64))
        return self._observe(self._sim_state())

    def perturb_velocities(self, std: float, rng: np.random.Generator) -> None:
        """Add ``N(0, std)`` rad/s to every hinge velocity.

        The observation is unchanged: it reads poses, and the velocities it shows are finite
        differences of them; the next step starts from the perturbed velocities.
        """
        self._qvel[:, 6:] += rng.normal(0.0, std, size=self._qvel[:, 6:].shape)
        self.batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)

    # -- stepping ------------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepResult:
        """Apply PD targets from ``actions (N, 69)`` for one 30 Hz control step."""
        cfg = self.config
        actions = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        if not np.all(np.isfinite(actions)):
            raise ValueError("actions contain NaN or infinite values")
        f1 = self.frame + 1 if cfg.feedforward else self.frame
        targets = control.pd_targets(actions, self.pool.hinge[f1], self.pool.hinge_vel[f1], self._kd_over_kp,
                                     cfg.action_scale, cfg.residual_actions, cfg.feedforward, self._lo, self._hi)
        t0 = time.perf_counter()
        self._prev_pos[:] = self._xpos[:, 1:]
        self._prev_rot[:] = self._xquat[:, 1:]
        self._ctrl[:] = targets
        self._draw_pushes()
        self._apply_assist()
        self.batch.step(nstep=self.config.physics.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
        t1 = time.perf_counter()
        self.timing["physics"] += t1 - t0

        self.frame += 1
        self.steps += 1
        switch = self.steps >= self.mask_switch
        if switch.any():
            ids = np.flatnonzero(switch)
            self.mask[ids] = cfg.masks.draw(self.rng, len(ids))
            self.mask_switch[ids] = self.steps[ids] + cfg.masks.next_switch(self.rng, len(ids))
        sim = self._sim_state()
        ref = self.pool.state(self.frame)
        mask = self._effective_mask()
        traj_now = self.pool.traj_now[self.frame]
        power = np.abs(self._force * self._qvel[:, 6:]).mean(axis=1)
        amp = None
        if self.amp_reward_fn is not None:
            prev = BodyState(self._prev_pos.copy(), self._prev_rot.copy(), sim.vel, sim.angvel)
            amp = self.amp_reward_fn(prev, sim)
        assist_bw = (self.assist_force + self.assist_torque) / self.weight
        terms = reward_terms(sim, ref, ref, mask, traj_now, actions, self.prev_actions, power, cfg.reward, amp,
                             assist_bw)  # fmt: skip
        ground = self.terrain.height_at(sim.pos[..., :2])
        reason = terminations(sim, ref, mask, traj_now, ground, self.steps, cfg.termination)
        self.prev_actions = actions
        t2 = time.perf_counter()
        self.timing["rewards"] += t2 - t1

        obs = self._observe(sim)
        done = reason != Termination.NONE
        final_obs = None
        if done.any():
            final_obs = obs.copy()
            ids = np.flatnonzero(done)
            t3 = time.perf_counter()
            self._reset_ids(ids)
            t4 = time.perf_counter()
            obs[ids] = self._observe(self._sim_state(ids), ids)
            t2 += t4 - t3  # reset time is counted under resets
        self.timing["observations"] += time.perf_counter() - t2
        return StepResult(obs, terms, (reason != Termination.NONE) & (reason != Termination.TIMEOUT),
                          reason == Termination.TIMEOUT, reason, final_obs)  # fmt: skip

    def _draw_pushes(self) -> None:
        """Start, continue or end the random pelvis pushes (``push_rate``)."""
        cfg = self.config
        if cfg.push_rate <= 0.0:
            return
        self.push_left = np.maximum(self.push_left - 1, 0)
        self.push[self.push_left == 0] = 0.0
        start = (self.push_left == 0) & (self.rng.random(self.num_envs) < cfg.push_rate * cv.CONTROL_DT)
        if start.any():
            k = int(start.sum())
            angle = self.rng.uniform(-np.pi, np.pi, k)
            size = self.rng.uniform(*cfg.push_force, k)
            self.push[start] = np.stack([np.cos(angle), np.sin(angle), np.zeros(k)], 1) * size[:, None]
            self.push_left[start] = max(1, round(cfg.push_seconds * cv.CONTROL_HZ))

    def _apply_assist(self) -> None:
        """Set the pelvis wrench: the assist toward the next reference frame (zero when off) plus any push."""
        cfg = self.config
        s = self.assist_scale
        if s <= 0.0:
            if self.push.any() or self._xfrc[:, 1].any():  # a push to apply, or an old wrench to clear
                self._xfrc[:] = 0.0
                self._xfrc[:, 1, :3] = self.push
                self.assist_force[:] = 0.0
                self.assist_torque[:] = 0.0
            return
        f1 = self.frame + 1
        ref_pos, ref_rot = self.pool.body.pos[f1, 0], self.pool.body.rot[f1, 0]
        ref_vel, ref_w = self.pool.body.vel[f1, 0], self.pool.body.angvel[f1, 0]
        quat = self._xquat[:, 1]
        force, torque = control.assist_wrench(s, cfg, self._xpos[:, 1], self._qvel[:, :3], quat,
                                              rot.quat_apply(quat, self._qvel[:, 3:6]), ref_pos, ref_vel, ref_rot,
                                              ref_w)  # fmt: skip
        self._xfrc[:, 1, :3] = force + self.push
        self._xfrc[:, 1, 3:] = torque
        self.assist_force[:] = np.linalg.norm(force, axis=1)
        self.assist_torque[:] = np.linalg.norm(torque, axis=1)

    # -- saving and restoring --------------------------------------------------------------------
    _STATE_FIELDS = ("frame", "steps", "mask", "mask_switch", "prev_actions", "_prev_pos", "_prev_rot", "push",
                     "push_left")
    _SIM_FIELDS = ("qpos", "qvel", "ctrl", "qacc_warmstart", "time")

    def get_state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue exactly from here (simulation state and bookkeeping)."""
        out = {f"sim_{k}": self.batch.bind(k).copy() for k in self._SIM_FIELDS}
        out |= {f"env{k}": getattr(self, k).copy() for k in self._STATE_FIELDS}
        out["envpool_frames"] = np.array(int(self.pool.starts[-1]))  # resuming onto another pool restarts
        return out

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore ``get_state`` output (the RNG is restored by the caller)."""
        for k in self._SIM_FIELDS:
            self.batch.bind(k)[:] = state[f"sim_{k}"]
        for k in self._STATE_FIELDS:
            if k in ("push", "push_left") and f"env{k}" not in state:
                continue  # saved before pushes existed: their defaults hold
            getattr(self, k)[...] = state[f"env{k}"]
        self.batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)

    # -- convenience ---------------------------------------------------------------------------
    def data(self, sim: int) -> mujoco.MjData:
        """An MjData copy of one simulation (for rendering or inspection)."""
        d = self.batch.get_data(sim)
        mujoco.mj_forward(self.model, d)
        return d
