"""Reference motions for the environment: a pool of planned pedestrians on the terrain.

Planning costs about 0.1 ms per frame, too much to repeat at every reset of a fast simulation, so
the environment draws episodes from a pool of plans made once: seeded random trajectories from
walkable points of the terrain, some with gestures composited in. Every frame's quantities that the
observations, rewards and reference-state initialisation need are precomputed here.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.layout import NUM_TRAJ_POINTS, TRAJ_SPACING_S
from pacer_plus_core.env.observations import BodyState
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.planner import PlannerConfig, plan
from pacer_plus_core.terrain import Terrain
from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory_on


@dataclass(frozen=True)
class ReferencePool:
    """Concatenated planned references (F frames over P plans).

    Attributes:
        body: reference body states ``(F, 24, ...)``.
        hinge: ``(F, 69)`` hinge angles; ``hinge_vel`` their rates (rad/s).
        root_vel: ``(F, 3)`` world linear velocity of the root; ``root_angvel_local`` its angular
            velocity in the root frame (MuJoCo's free-joint convention).
        content_mask: ``(F, 24)`` where a plan shows composited content (gestures).
        traj_now: ``(F, 2)`` the trajectory target at the frame's time.
        traj_future: ``(F, 10, 2)`` targets 0.5 … 5 s ahead.
        starts: ``(P + 1,)`` first frame of each plan.
    """

    body: BodyState
    hinge: np.ndarray
    hinge_vel: np.ndarray
    root_vel: np.ndarray
    root_angvel_local: np.ndarray
    content_mask: np.ndarray
    traj_now: np.ndarray
    traj_future: np.ndarray
    starts: np.ndarray

    @property
    def num_plans(self) -> int:
        """P."""
        return len(self.starts) - 1

    def ahead(self, frames: np.ndarray, k: int) -> np.ndarray:
        """Global frame indices ``k`` frames after ``frames``, held at each one's plan's last frame."""
        last = self.starts[np.searchsorted(self.starts, frames, side="right")] - 1
        return np.minimum(frames + k, last)

    def preview(self, frames: np.ndarray, offsets: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """The reference ``offsets`` frames ahead, within each plan: ``compute_observations``' ``preview``.

        Returns world body positions ``(N, K, 24, 3)`` and rotations ``(N, K, 24, 4)``.
        """
        idx = np.stack([self.ahead(frames, k) for k in offsets], axis=1)
        return self.body.pos[idx], self.body.rot[idx]

    def state(self, frames: np.ndarray) -> BodyState:
        """Reference body state at global frame indices."""
        b = self.body
        return BodyState(b.pos[frames], b.rot[frames], b.vel[frames], b.angvel[frames])


def pool_from_plans(results) -> ReferencePool:
    """A pool from already planned references (``planner.PlanResult``s), e.g. evaluation cases."""
    fields: dict[str, list[np.ndarray]] = {k: [] for k in ("pos", "rot", "hinge", "cmask", "now", "future")}
    starts = [0]
    for result in results:
        _append(fields, result)
        starts.append(starts[-1] + result.reference.num_frames)
    return _finish(fields, starts)


def _append(fields: dict[str, list[np.ndarray]], result) -> None:
    ref = result.reference
    pos, grot = forward_kinematics(ref.local_rot, ref.root_pos)
    times = result.times
    fields["pos"].append(pos)
    fields["rot"].append(grot)
    fields["hinge"].append(mc.hinge_angles(ref))
    fields["cmask"].append(result.content_mask)
    fields["now"].append(result.trajectory.position(times))
    future = times[:, None] + TRAJ_SPACING_S * np.arange(1, NUM_TRAJ_POINTS + 1)
    fields["future"].append(result.trajectory.position(future))


def build_pool(
    terrain: Terrain,
    n_plans: int = 32,
    duration: float = 20.0,
    seed: int = 0,
    content_prob: float = 0.5,
    sampler: SamplerConfig | None = None,
    planner: PlannerConfig | None = None,
) -> ReferencePool:
    """Plan ``n_plans`` pedestrians on ``terrain`` (seeded), every path on the terrain.

    Paths that would leave the height field are drawn again (``sample_trajectory_on``): beyond its
    border the simulation has no ground, only the planner's clamped height function.

    Raises:
        ValueError: no path of this length fits on the terrain.
    """
    planner = planner or PlannerConfig()
    rng = np.random.default_rng(seed)
    gestures = [g for g in gesture_clips().values() if g.name != "stand_idle"]
    cfg = sampler or SamplerConfig(duration=duration)
    fields: dict[str, list[np.ndarray]] = {k: [] for k in ("pos", "rot", "hinge", "cmask", "now", "future")}
    starts = [0]
    for _ in range(n_plans):
        traj = sample_trajectory_on(rng, terrain, cfg)
        content = gestures[rng.integers(len(gestures))] if rng.random() < content_prob else None
        t0 = float(traj.times[0])
        c_start = t0 + rng.uniform(0.5, max(duration - 5.0, 1.0))
        result = plan(traj, content=content, content_start=c_start, height_fn=terrain, duration=duration,
                      config=planner)  # fmt: skip
        _append(fields, result)
        starts.append(starts[-1] + result.reference.num_frames)
    return _finish(fields, starts)


def _finish(fields: dict[str, list[np.ndarray]], starts: list[int]) -> ReferencePool:
    pos, grot = np.concatenate(fields["pos"]), np.concatenate(fields["rot"])
    hinge = np.concatenate(fields["hinge"])
    fps = float(cv.CONTROL_HZ)
    vel, angvel, hinge_vel = np.empty_like(pos), np.empty_like(pos), np.empty_like(hinge)
    for a, b in itertools.pairwise(starts):  # differences never cross plans
        vel[a:b] = mc.linear_velocity(pos[a:b], fps)
        angvel[a:b] = mc.angular_velocity(grot[a:b], fps)
        hinge_vel[a:b] = np.gradient(np.unwrap(hinge[a:b], axis=0), 1.0 / fps, axis=0)
    root_angvel_local = rot.quat_apply(rot.quat_conjugate(grot[:, 0]), angvel[:, 0])
    return ReferencePool(
        body=BodyState(pos, grot, vel, angvel), hinge=hinge, hinge_vel=hinge_vel, root_vel=vel[:, 0].copy(),
        root_angvel_local=root_angvel_local, content_mask=np.concatenate(fields["cmask"]),
        traj_now=np.concatenate(fields["now"]), traj_future=np.concatenate(fields["future"]),
        starts=np.array(starts),
    )  # fmt: skip
