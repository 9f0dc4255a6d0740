"""Reference motions for the environment: a pool of planned pedestrians on the terrain.

Planning costs about 0.1 ms per frame, too much to repeat at every reset of a fast simulation, so
the environment draws episodes from a pool of plans made once: seeded random trajectories from
walkable points of the terrain, some with gestures composited in. Every frame's quantities that the
observations, rewards and reference-state initialisation need are precomputed here.

A plan may be *re-pathed* the way the runtime re-paths a pedestrian: its first path is followed to
its end or cut mid-walk, and a new path from where the reference stands takes over with a plan of
its own that starts afresh (turning on the spot first, ``trajectory.turn_first``) and ends standing.
The new plan is blended in from the pose it replaces over ``BLEND_S`` (``blend``), as
``runtime.Simulation`` blends every re-planned pedestrian, so the reference stays continuous. Each
piece is a *segment*: look-aheads and previews stay within it, so nothing of the next path is seen
before the switch, as at runtime.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.layout import NUM_TRAJ_POINTS, TRAJ_SPACING_S
from pacer_plus_core.env.observations import BodyState
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.motion.skeleton import forward_kinematics, global_to_local
from pacer_plus_core.planner import PlannerConfig, plan
from pacer_plus_core.terrain import Terrain
from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory_on, turn_first

BLEND_S = 0.5
"""Seconds over which a new plan is blended in from the pose it replaces (runtime and pool alike)."""


_FIELDS = ("pos", "rot", "hinge", "cmask", "now", "future")
"""The per-frame arrays ``_append`` collects for each plan (``_finish`` makes the pool of them)."""


def blend_keep(k: np.ndarray) -> np.ndarray:
    """Share of the old pose's offset kept ``k`` frames into a blend: 1 → 0, smooth at both ends."""
    w = np.clip(np.asarray(k, dtype=np.float64) / (BLEND_S * cv.CONTROL_HZ), 0.0, 1.0)
    return 0.5 + 0.5 * np.cos(np.pi * w)


Pose = tuple[np.ndarray, np.ndarray, np.ndarray]
"""Body positions ``(24, 3)``, rotations ``(24, 4)`` and hinge angles ``(69,)``."""


def blend_offsets(shown: Pose, target: Pose) -> Pose:
    """Offsets (position, rotation, hinge) from a ``target`` pose (pos, rot, hinge) to the ``shown`` one."""
    d_hinge = (shown[2] - target[2] + np.pi) % (2.0 * np.pi) - np.pi  # the short way round
    return shown[0] - target[0], rot.quat_mul(shown[1], rot.quat_conjugate(target[1])), d_hinge


def apply_blend(pos: np.ndarray, quat: np.ndarray, hinge: np.ndarray, offsets, keep: np.ndarray):
    """Poses ``(…, 24, 3)``, ``(…, 24, 4)``, ``(…, 69)`` with ``keep`` (``(…,)``) of ``offsets`` added."""
    d_pos, d_rot, d_hinge = offsets
    keep = np.asarray(keep, dtype=np.float64)
    k_b = np.broadcast_to(keep[..., None], quat.shape[:-1])
    ident = rot.quat_identity(quat.shape[:-1])
    quat = rot.quat_mul(rot.quat_slerp(ident, np.broadcast_to(d_rot, quat.shape), k_b), quat)
    return pos + keep[..., None, None] * d_pos, quat, hinge + keep[..., None] * d_hinge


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
        segments: ``(S + 1,)`` first frame of each continuous piece (every plan start, and the
            switches of re-pathed plans); None: the plans.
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
    segments: np.ndarray | None = None

    @property
    def num_plans(self) -> int:
        """P."""
        return len(self.starts) - 1

    def ahead(self, frames: np.ndarray, k: int) -> np.ndarray:
        """Global frame indices ``k`` frames after ``frames``, held at each one's segment's last frame."""
        seg = self.starts if self.segments is None else self.segments
        last = seg[np.searchsorted(seg, frames, side="right")] - 1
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

    def frame_arrays(self) -> dict[str, np.ndarray]:
        """The per-frame arrays by name (``FRAME_LAYOUT``'s), the body state's as ``body.pos`` … ``body.angvel``."""
        b = self.body
        return {"body.pos": b.pos, "body.rot": b.rot, "body.vel": b.vel, "body.angvel": b.angvel,
                "hinge": self.hinge, "hinge_vel": self.hinge_vel, "root_vel": self.root_vel,
                "root_angvel_local": self.root_angvel_local, "content_mask": self.content_mask,
                "traj_now": self.traj_now, "traj_future": self.traj_future}  # fmt: skip

    @staticmethod
    def of_frame_arrays(arrays: dict[str, np.ndarray], starts: np.ndarray,
                        segments: np.ndarray | None = None) -> ReferencePool:  # fmt: skip
        """The pool of ``frame_arrays``-named arrays (views are kept, not copied)."""
        body = BodyState(arrays["body.pos"], arrays["body.rot"], arrays["body.vel"], arrays["body.angvel"])
        return ReferencePool(body, arrays["hinge"], arrays["hinge_vel"], arrays["root_vel"],
                             arrays["root_angvel_local"], arrays["content_mask"], arrays["traj_now"],
                             arrays["traj_future"], np.asarray(starts), segments)  # fmt: skip


FRAME_LAYOUT: dict[str, tuple[tuple[int, ...], type]] = {
    "body.pos": ((cv.NUM_BODIES, 3), np.float64), "body.rot": ((cv.NUM_BODIES, 4), np.float64),
    "body.vel": ((cv.NUM_BODIES, 3), np.float64), "body.angvel": ((cv.NUM_BODIES, 3), np.float64),
    "hinge": ((cv.NUM_DOF,), np.float64), "hinge_vel": ((cv.NUM_DOF,), np.float64), "root_vel": ((3,), np.float64),
    "root_angvel_local": ((3,), np.float64), "content_mask": ((cv.NUM_BODIES,), np.bool_),
    "traj_now": ((2,), np.float64), "traj_future": ((NUM_TRAJ_POINTS, 2), np.float64),
}  # fmt: skip
"""Each per-frame array of a ``ReferencePool``: its shape after the frame axis and its type."""


def pool_from_plans(results, blend: tuple | None = None, out: dict[str, np.ndarray] | None = None) -> ReferencePool:
    """A pool from already planned references (``planner.PlanResult``s), e.g. evaluation cases.

    Args:
        blend: ``(shown, frame)``: blend the first plan in from the ``shown`` (pos, rot, hinge)
            pose from its frame ``frame`` on (a runtime re-path; the frames before it are the plan's).
        out: arrays to write the pool into, by ``FRAME_LAYOUT`` name, of the plans' total length
            (a ``runtime.planning.PoolArena``'s rows).
    """
    fields: dict[str, list[np.ndarray]] = {k: [] for k in _FIELDS}
    starts = [0]
    for i, result in enumerate(results):
        _append(fields, result, blend=blend if i == 0 else None)
        starts.append(starts[-1] + result.reference.num_frames)
    return _finish(fields, starts, out=out)


def blend_pool(pool: ReferencePool, result, shown: tuple, frame: int) -> ReferencePool:
    """``pool_from_plans([result], blend=(shown, frame))`` made from ``pool = pool_from_plans([result])``, in place.

    Only the blended frames and the differences next to them are computed again, into ``pool``'s
    arrays (pass a pool of your own): a runtime re-path blends in, and the pool of the whole plan is
    made beforehand, off the loop (a 24 s plan's pool costs ~20 ms, its blend a few). The same values
    as the whole computation, to rounding (1e-14). Returns ``pool``.
    """
    ref = result.reference
    total = ref.num_frames
    f0 = int(np.clip(frame, 0, total - 1))
    n = min(total - f0, int(np.ceil(BLEND_S * cv.CONTROL_HZ)))
    lo, hi = max(f0 - 2, 0), min(f0 + n + 2, total)  # the window whose differences are needed
    fields: dict[str, list[np.ndarray]] = {k: [] for k in _FIELDS}
    window = dataclasses.replace(ref, root_pos=ref.root_pos[lo:hi], local_rot=ref.local_rot[lo:hi],
                                 mask=None if ref.mask is None else ref.mask[lo:hi])  # fmt: skip
    part = dataclasses.replace(result, reference=window, content_mask=result.content_mask[lo:hi],
                               start_time=result.start_time + lo / cv.CONTROL_HZ)  # fmt: skip
    _append(fields, part, blend=(shown, f0 - lo))
    w = _finish(fields, [0, hi - lo])
    a, b = max(f0 - 1, 0), min(f0 + n + 1, total)  # frames whose values or differences changed
    keep = slice(a - lo, b - lo)
    for name in ("pos", "rot", "vel", "angvel"):
        getattr(pool.body, name)[a:b] = getattr(w.body, name)[keep]
    for name in ("hinge", "hinge_vel", "root_vel", "root_angvel_local"):
        getattr(pool, name)[a:b] = getattr(w, name)[keep]
    return pool


def _append(fields: dict[str, list[np.ndarray]], result, frames: int | None = None,
            blend: tuple | None = None) -> None:  # fmt: skip
    """Append a plan's per-frame quantities (its first ``frames`` frames; None: all).

    ``blend``: ``(shown, frame)``, the plan blended in from the ``shown`` (pos, rot, hinge) pose at its
    ``frame`` (``pool_from_plans``): joint by joint in the skeleton's own terms (the offset of each
    local rotation and of the root position decays over ``BLEND_S``), then forward kinematics, so that
    every blended frame is a pose of the body (a world-space blend of positions and rotations is not).
    """
    ref = result.reference
    keep = slice(None) if frames is None else slice(0, frames)
    local, root = ref.local_rot, ref.root_pos
    if blend is not None:
        shown, f0 = blend
        f0 = int(np.clip(f0, 0, ref.num_frames - 1))
        n = min(ref.num_frames - f0, int(np.ceil(BLEND_S * cv.CONTROL_HZ)))
        part, weight = slice(f0, f0 + n), blend_keep(np.arange(n))
        d_rot = rot.quat_mul(global_to_local(shown[1]), rot.quat_conjugate(local[f0]))  # (24, 4)
        local, root = local.copy(), root.copy()
        ident = rot.quat_identity((n, cv.NUM_BODIES))
        share = np.repeat(weight[:, None], cv.NUM_BODIES, 1)
        local[part] = rot.quat_mul(rot.quat_slerp(ident, np.broadcast_to(d_rot, ident.shape), share), local[part])
        root[part] += weight[:, None] * (shown[0][0] - root[f0])
    pos, grot = forward_kinematics(local, root)
    hinge = mc.hinges_of(local)
    times = result.times[keep]
    fields["pos"].append(pos[keep])
    fields["rot"].append(grot[keep])
    fields["hinge"].append(hinge[keep])
    fields["cmask"].append(result.content_mask[keep])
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
    repath_prob: float = 0.0,
) -> ReferencePool:
    """Plan ``n_plans`` pedestrians on ``terrain`` (seeded), every path on the terrain.

    Paths that would leave the height field are drawn again (``sample_trajectory_on``): beyond its
    border the simulation has no ground, only the planner's clamped height function. A share
    ``repath_prob`` of the plans is re-pathed (``_repathed``; about ``duration`` + 1 s long).

    Raises:
        ValueError: no path of this length fits on the terrain.
    """
    planner = planner or PlannerConfig()
    rng = np.random.default_rng(seed)
    gestures = [g for g in gesture_clips().values() if g.name != "stand_idle"]
    cfg = sampler or SamplerConfig(duration=duration)
    fields: dict[str, list[np.ndarray]] = {k: [] for k in _FIELDS}
    starts, segments = [0], [0]
    for _ in range(n_plans):
        content = gestures[rng.integers(len(gestures))] if rng.random() < content_prob else None
        if rng.random() < repath_prob:
            pieces = _repathed(rng, terrain, cfg, planner, content, duration)
        else:
            traj = sample_trajectory_on(rng, terrain, cfg)
            c_start = float(traj.times[0]) + rng.uniform(0.5, max(duration - 5.0, 1.0))
            pieces = [(plan(traj, content=content, content_start=c_start, height_fn=terrain, duration=duration,
                            config=planner), None, None)]  # fmt: skip
        for result, frames, shown in pieces:
            _append(fields, result, frames, blend=None if shown is None else (shown, 0))
            segments.append(segments[-1] + (result.reference.num_frames if frames is None else frames))
        starts.append(segments[-1])
    return _finish(fields, starts, segments)


SWITCH_AT_END = 0.5
"""Share of re-pathed plans whose first path is followed to its end (where the runtime's bench gives a
new one); the rest switch mid-walk (a path re-published by a planner, the node's path topic)."""


def _repathed(rng: np.random.Generator, terrain: Terrain, cfg: SamplerConfig, planner: PlannerConfig,
              content, duration: float) -> list[tuple]:  # fmt: skip
    """The pieces ``(PlanResult, frames kept, pose blended from)`` of a re-pathed plan, ~``duration`` + 1 s.

    The first path (3 s to ``duration`` − 4 s, with the content if any) is planned as the runtime plans
    it (to its end plus 1 s) and cut at its end or at a random time; the second starts at the
    reference's pelvis there, fills the rest of ``duration`` and ends standing. Where no second path
    fits on the terrain the first is kept whole.
    """
    first_s = rng.uniform(3.0, max(duration - 4.0, 3.5))
    traj = sample_trajectory_on(rng, terrain, dataclasses.replace(cfg, duration=first_s))
    t0 = float(traj.times[0])
    c_start = t0 + rng.uniform(0.5, max(first_s - 2.0, 1.0))
    first = plan(traj, content=content, content_start=c_start if content is not None else None, height_fn=terrain,
                 config=planner)  # fmt: skip
    switch_s = float(traj.times[-1]) if rng.random() < SWITCH_AT_END else rng.uniform(1.5, float(traj.times[-1]))
    cut = int(np.clip(np.searchsorted(first.times, t0 + switch_s), 1, first.reference.num_frames))
    at = first.reference.root_pos[cut - 1, :2]
    try:
        second_traj = sample_trajectory_on(rng, terrain, dataclasses.replace(cfg, duration=duration - switch_s),
                                           start=(float(at[0]), float(at[1])))  # fmt: skip
    except ValueError:  # nothing from here stays on the terrain
        return [(first, None, None)]
    heading = float(rot.heading_angle(first.reference.local_rot[cut - 1, 0]))  # the root's world rotation
    second = plan(turn_first(second_traj, heading), height_fn=terrain, config=planner)  # turned to first, as at runtime
    return [(first, cut, None), (second, None, plan_pose(first, cut))]


def plan_pose(result, frame: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A plan's (body positions, rotations, hinge angles) at ``frame`` (held at its last)."""
    ref = result.reference
    f = min(int(frame), ref.num_frames - 1)
    pos, grot = forward_kinematics(ref.local_rot[f : f + 1], ref.root_pos[f : f + 1])
    return pos[0], grot[0], mc.hinges_of(ref.local_rot[f : f + 1])[0]


def _finish(fields: dict[str, list[np.ndarray]], starts: list[int], segments: list[int] | None = None,
            out: dict[str, np.ndarray] | None = None) -> ReferencePool:  # fmt: skip
    """The pool of ``_append``'s fields, its arrays written into ``out`` (``FRAME_LAYOUT``-named) if given."""
    total = starts[-1]
    arrays = out if out is not None else {name: np.empty((total, *shape), dtype)
                                          for name, (shape, dtype) in FRAME_LAYOUT.items()}  # fmt: skip
    for name, field in (("body.pos", "pos"), ("body.rot", "rot"), ("hinge", "hinge"), ("content_mask", "cmask"),
                        ("traj_now", "now"), ("traj_future", "future")):  # fmt: skip
        np.concatenate(fields[field], out=arrays[name])
    pos, grot, hinge = arrays["body.pos"], arrays["body.rot"], arrays["hinge"]
    vel, angvel, hinge_vel = arrays["body.vel"], arrays["body.angvel"], arrays["hinge_vel"]
    fps = float(cv.CONTROL_HZ)
    for a, b in itertools.pairwise(starts if segments is None else segments):  # differences never cross a switch
        vel[a:b] = mc.linear_velocity(pos[a:b], fps)
        angvel[a:b] = mc.angular_velocity(grot[a:b], fps)
        hinge_vel[a:b] = mc.hinge_velocity(hinge[a:b], fps)
    arrays["root_vel"][:] = vel[:, 0]
    arrays["root_angvel_local"][:] = rot.quat_apply(rot.quat_conjugate(grot[:, 0]), angvel[:, 0])
    segs = None if segments is None or segments == starts else np.array(segments)
    return ReferencePool.of_frame_arrays(arrays, np.array(starts), segs)
