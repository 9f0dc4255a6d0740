"""Kinematic locomotion planner: a trajectory in, a full-body reference motion out.

Stages: ``run_matching`` (which database frame to show, where the root goes), ``assemble`` (poses
with inertialised transitions), ``footlock.place_feet`` (planted feet pinned, terrain).

Motion matching over the shipped locomotion: every ``search_every`` frames (or when a clip ends)
the database frame whose features best match the current pose and the *desired* future path is
found; playback jumps there with an inertialised transition (the pose offset at the jump decays
with a half-life, so nothing pops). Root motion comes from the clips and is corrected toward the
trajectory by at most a fraction of the clip's own step, so the correction never shows as sliding.

The loop only does scalar bookkeeping; poses are assembled for all frames at once afterwards.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core import rotations_jit as rj
from pacer_plus_core.planner.database import HORIZONS, PACE_HORIZONS, MotionDatabase, default_database
from pacer_plus_core.planner.footlock import FootLockConfig, place_feet
from pacer_plus_core.trajectory import Trajectory

HeightFn = Callable[[np.ndarray], np.ndarray]
"""Terrain: world xy ``(..., 2)`` → ground height ``(...)`` (m)."""


@dataclass(frozen=True)
class PlannerConfig:
    """Planner settings.

    Attributes:
        search_every: frames between searches (0.33 s at 30 fps).
        blend_halflife: half-life (s) of the inertialisation offset after a transition.
        min_jump: a match within this many frames of the current one in the same clip is ignored.
        switch_margin: jump only when the best match beats continuing by this feature distance.
        correction_gain: fraction of the root position error removed per frame.
        correction_fraction: the correction may move the root at most this fraction of the clip's
            own step per frame, plus ``correction_floor`` (m) while a walk is played, so slow clips
            still converge (none while the idle clip plays: the root stays over the planted feet).
        correction_floor: see above (m/frame).
        heading_gain: fraction of the heading error toward the path removed per frame.
        max_turn_rate: cap on that heading correction (rad/s).
        lookahead: the path point this far ahead (s) defines the heading to steer toward.
        styles: database clip styles.
        foot_lock: pin planted feet with leg IK (removes transition and correction sliding).
        hold_foot_heading: planted feet also keep their touch-down heading
            (``footlock.FootLockConfig.hold_heading``).
        footprint_support: feet stand on the highest terrain under their soles, swing feet ramp up
            to steps before reaching them (``footlock.FootLockConfig.footprint``); off: the terrain
            under the ankle only.
        speed_gate: the played frame's root must travel, over each of ``PACE_HORIZONS`` (0.1, 1/3,
            2/3 and 1 s), between ``speed_gate`` times and ``1 / speed_gate`` times the distance the
            path itself covers in that time plus the root's lag behind the path (made up within a
            third of a second at most), ± ``speed_gate_slack`` m at 1 s and proportionally less at
            the shorter horizons; a frame outside that band is searched away from at once, and
            searches only take frames inside it. Without it a walk clip's own pause (the library's
            long walks stop now and then) was played on a constant-speed path, and the root then
            lunged after the path (``training/lab/LOG.md``, 2026-12-17). 0: off.
        speed_gate_slack: see above (m).
        speed_gate_keep: the frame being played is only searched away from when it leaves the band
            of ``speed_gate * speed_gate_keep`` (hysteresis: fewer transitions).
        max_yaw_rate: cap on the root's total yaw rate (clip turn plus heading correction, rad/s);
            0: off. A cap walks sharp corners as arcs instead of the library's pivots.
        root_inertia: inertialise the root's velocity at transitions as the pose is (the offset
            between the shown and the new clip's root step decays with ``blend_halflife``). Off:
            the root takes the new clip's velocity at once, e.g. 0.84 -> 0.23 m/s in one frame
            where a walk ends (``training/lab/LOG.md``, 2026-12-18). On by default: with
            ``path_smoothing`` the kinematic suites' trajectory error, foot sliding, floating and
            jitter are all lower than without.
        path_smoothing: follow the path averaged over ``±path_smoothing`` s
            (``Trajectory.smoothed``): corners, stops and changes of pace at a bounded acceleration
            (``|dv| / path_smoothing``) instead of in one instant. The path's sharp corners otherwise
            leave the root behind and have it catch up at up to twice the path's speed (a 172°
            reversal at 1.3 m/s: 0.42 m behind, then 2.4 m/s; ``training/lab/LOG.md``, 2026-12-18). 0: off.
            0.9 s by default: a search with the true simulator gets the body through the standard
            suite's 172° reversal at 1.3 m/s with 0.9 and not with 0.6; 1.2 puts the reference itself
            0.5 m off the path at sharp corners.
    """

    search_every: int = 10
    blend_halflife: float = 0.12
    min_jump: int = 4
    switch_margin: float = 1.0
    correction_gain: float = 0.15
    correction_fraction: float = 0.35
    correction_floor: float = 0.004
    heading_gain: float = 0.12
    max_turn_rate: float = 1.5
    lookahead: float = 0.6
    styles: tuple[str, ...] = ("walk", "turn", "jog", "run", "idle")
    foot_lock: bool = True
    hold_foot_heading: bool = False
    footprint_support: bool = True
    speed_gate: float = 0.6
    speed_gate_slack: float = 0.15
    speed_gate_keep: float = 0.7
    max_yaw_rate: float = 0.0
    root_inertia: bool = True
    path_smoothing: float = 0.9


STILL_PATH = 0.02
"""m: a path that moves less than this over the next second stands still (the pace band's upper slack is
then ``STILL_SLACK``)."""

STILL_SLACK = 0.03
"""m at 1 s: the pace band's upper slack where the path stands still (the idle clip's root sways less)."""


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class _PathSamples:
    """The trajectory sampled once for every planned frame (the loop then only indexes arrays)."""

    now: np.ndarray  # (T, 2) desired position
    ahead: np.ndarray  # (T, 2) position ``lookahead`` seconds later
    heading: np.ndarray  # (T,) path heading
    future: np.ndarray  # (T, H, 2) positions at the feature horizons
    future_heading: np.ndarray  # (T, H)
    pace: np.ndarray  # (T, P, 2) positions at the pace horizons (``PACE_HORIZONS``)

    @staticmethod
    def of(traj: Trajectory, times: np.ndarray, lookahead: float) -> _PathSamples:
        horizons = times[:, None] + np.array(HORIZONS) / cv.CONTROL_HZ
        pace = times[:, None] + np.array(PACE_HORIZONS) / cv.CONTROL_HZ
        return _PathSamples(traj.position(times), traj.position(times + lookahead), traj.heading(times),
                            traj.position(horizons), traj.heading(horizons), traj.position(pace))  # fmt: skip

    @staticmethod
    def followed(traj: Trajectory, cfg: PlannerConfig, n_frames: int, start_time: float) -> _PathSamples:
        """The samples of ``n_frames`` frames from ``start_time`` along the path the planner follows.

        That is ``traj`` smoothed over ``cfg.path_smoothing``, far enough past the last frame for every look-ahead.
        """
        dt = 1.0 / cv.CONTROL_HZ
        end = start_time + n_frames * dt + max(cfg.lookahead, HORIZONS[-1] * dt, PACE_HORIZONS[-1] * dt) + 1.0
        followed = traj.smoothed(cfg.path_smoothing, span=(start_time - 1.0, end))
        return _PathSamples.of(followed, start_time + np.arange(n_frames) * dt, cfg.lookahead)


def _query(db: MotionDatabase, i: int, path: _PathSamples, f: int, p: np.ndarray, theta: float) -> np.ndarray:
    out = db.features[i] * db.scale  # the current pose part comes from the frame being played
    c, s = math.cos(-theta), math.sin(-theta)
    d = path.future[f] - p
    n = len(HORIZONS)
    out[0 : 2 * n : 2] = c * d[:, 0] - s * d[:, 1]
    out[1 : 2 * n : 2] = s * d[:, 0] + c * d[:, 1]
    yaw = path.future_heading[f] - theta
    out[2 * n : 4 * n : 2] = np.cos(yaw)
    out[2 * n + 1 : 4 * n : 2] = np.sin(yaw)
    return out


@dataclass(frozen=True)
class Playback:
    """What the matching loop decided for every frame.

    Attributes:
        index: ``(T,)`` database frame played.
        root_xy: ``(T, 2)`` character root on the ground.
        yaw: ``(T,)`` character heading.
        since: ``(T,)`` seconds since the last transition.
        offset_id: ``(T,)`` which transition offset applies.
        offsets: ``(K, 24, 4)`` inertialisation offsets (row 0 of each: the root's tilt).
        z_offsets: ``(K,)`` root-height offsets.
    """

    index: np.ndarray
    root_xy: np.ndarray
    yaw: np.ndarray
    since: np.ndarray
    offset_id: np.ndarray
    offsets: np.ndarray
    z_offsets: np.ndarray


def _detilt(db: MotionDatabase, i: int | np.ndarray) -> np.ndarray:
    """Database pose of frame(s) i with the root's yaw removed, ``(..., 24, 4)``."""
    q = db.local_rot[i].copy()
    q[..., 0, :] = rot.quat_mul(rot.quat_from_heading(np.asarray(-db.yaw[i])), q[..., 0, :])
    return q


def _decay(halflife: float, since: np.ndarray) -> np.ndarray:
    return np.exp(-np.log(2.0) * since / halflife)


def _pose_with_offset(offset: np.ndarray, base: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``base`` rotations ``(..., 4)`` turned by ``weight`` ``(...)`` of ``offset``: slerp(1, offset, weight) * base."""
    out = np.empty(base.shape)
    flat_offset = np.ascontiguousarray(offset, dtype=np.float64).reshape(-1, 4)
    flat_weight = np.ascontiguousarray(np.broadcast_to(weight, base.shape[:-1]), dtype=np.float64).reshape(-1)
    flat_base = np.ascontiguousarray(base, dtype=np.float64).reshape(-1, 4)
    _pose_with_offset_kernel(flat_offset, flat_weight, flat_base, out.reshape(-1, 4))
    return out


@numba.njit(cache=True, nogil=True)
def _pose_with_offset_kernel(offset, weight, base, out):  # pragma: no cover - compiled
    for m in range(len(out)):
        turn = rj.quat_slerp((1.0, 0.0, 0.0, 0.0), rj.quat(offset, m), weight[m])
        out[m] = rj.quat_mul(turn, rj.quat(base, m))


def run_matching(traj: Trajectory, db: MotionDatabase, cfg: PlannerConfig, n_frames: int,
                 start_time: float) -> Playback:  # fmt: skip
    """The motion-matching loop over ``n_frames`` frames from ``start_time``.

    The per-frame bookkeeping runs on Python floats and lists (``MotionDatabase.rows``): on arrays of
    two to four numbers numpy's call overhead was most of a plan's time. ``run_matching_many`` is
    this loop over many paths at once; a change here is made there too (``tests/test_planner.py``
    checks that the two make the same plans).
    """
    dt = 1.0 / cv.CONTROL_HZ
    path = _PathSamples.followed(traj, cfg, n_frames, start_time)
    rows = db.rows
    p = path.now[0].copy()
    theta = float(path.heading[0])
    slack_a = cfg.speed_gate_slack * np.array(PACE_HORIZONS) / PACE_HORIZONS[-1]  # m, per pace horizon
    still_slack_a = STILL_SLACK * np.array(PACE_HORIZONS) / PACE_HORIZONS[-1]
    catch_up = [min(h / HORIZONS[0], 1.0) for h in PACE_HORIZONS]  # fraction of the lag made up by each horizon
    slack = slack_a.tolist()
    # frames where the path stands still for the next second: there the band's upper slack is only the
    # idle clip's sway (a walk clip's own pause, 0.1 m/s, shuffled a stopped pedestrian in place)
    still = (np.linalg.norm(path.pace[:, -1] - path.now, axis=1) < STILL_PATH).tolist()
    now, ahead, heading, pace = path.now.tolist(), path.ahead.tolist(), path.heading.tolist(), path.pace.tolist()
    gate = cfg.speed_gate
    horizons = range(len(PACE_HORIZONS))

    def pace_want(f: int, px: float, py: float) -> list[float]:
        """The path's own displacement over each pace horizon plus the lag made up over a second."""
        (nx, ny), pf = now[f], pace[f]
        return [math.hypot(pf[h][0] - nx + catch_up[h] * (nx - px), pf[h][1] - ny + catch_up[h] * (ny - py))
                for h in horizons]  # fmt: skip

    def pace_band(f: int, want: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` per pace horizon at frame ``f`` (any pace with the gate off)."""
        if gate <= 0:
            return np.full(len(PACE_HORIZONS), -np.inf), np.full(len(PACE_HORIZONS), np.inf)
        w = np.array(want)
        return gate * w - slack_a, w / gate + (still_slack_a if still[f] else slack_a)

    # the first frame: a moving path starts from the first walk frame's pose features; a path that
    # stands still is matched on the path and pace alone, so a pedestrian that starts standing starts
    # in the idle clip (not mid-stride, which shuffles at 1 m/s with a foot off the ground)
    q0 = _query(db, int(db.tree_index[0]), path, 0, p, theta)
    if still[0]:
        i = db.query_start(q0, *pace_band(0, pace_want(0, float(p[0]), float(p[1]))))
    else:
        i, _ = db.query(q0)
    px, py = float(p[0]), float(p[1])
    index = [0] * n_frames
    root_xy = [(0.0, 0.0)] * n_frames
    yaw = [0.0] * n_frames
    since = [0.0] * n_frames
    offset_id = [0] * n_frames
    offsets = [rot.quat_identity((cv.NUM_BODIES,))]
    z_offsets = [0.0]
    last_jump, last_jump_f = 0.0, 0
    step_x = step_y = 0.0  # the root step last shown, in the character's heading frame
    off_x = off_y = 0.0  # shown minus new clip's step at the last transition (root_inertia)
    max_turn = cfg.max_turn_rate * dt
    max_yaw = cfg.max_yaw_rate * dt
    keep = gate * cfg.speed_gate_keep
    for f in range(n_frames):
        t = start_time + f * dt
        if f > 0:
            step_ok = rows.has_next[i]
            jumped = False
            off_pace = False
            if gate > 0:
                want = pace_want(f, px, py)
                if step_ok and f - last_jump_f >= cfg.min_jump:  # keeping a frame takes a wider band than choosing one
                    nxt = rows.future_dist[i + 1]
                    off_pace = not all(keep * want[h] - slack[h] <= nxt[h] <= want[h] / keep + slack[h]
                                       for h in horizons)  # fmt: skip
            if not step_ok or off_pace or f % cfg.search_every == 0:
                q = _query(db, i + 1 if step_ok else i, path, f, np.array((px, py)), theta)
                j, best = db.query_within(q, *pace_band(f, want)) if gate > 0 else db.query(q)
                same = rows.segment[j] == rows.segment[i] and abs(j - (i + 1)) < cfg.min_jump
                # keep playing unless the best match is clearly better (fewer blends, less sliding)
                # or the frame played is off the path's pace
                worth = not step_ok or off_pace or best < db.distance(q, i + 1) - cfg.switch_margin
                if worth and not same:
                    # inertialise: the output just shown becomes (offset ⊗ new pose), offset decays
                    w = _decay(cfg.blend_halflife, np.full(cv.NUM_BODIES, since[f - 1]))
                    shown = _pose_with_offset(offsets[offset_id[f - 1]], _detilt(db, i), w)
                    offsets.append(rot.quat_mul(shown, rot.quat_conjugate(_detilt(db, j))))
                    z_prev = rows.root_z[i] + z_offsets[offset_id[f - 1]] * float(w[0])
                    z_offsets.append(z_prev - rows.root_z[j])
                    last_jump, last_jump_f = t, f
                    i, jumped = j, True
            if not jumped:
                i += 1
            # root motion of the clip, in the character's heading frame
            prev = i - 1 if rows.has_next[i - 1] and rows.segment[i - 1] == rows.segment[i] else i
            dx, dy = rows.root_x[i] - rows.root_x[prev], rows.root_y[i] - rows.root_y[prev]
            rel = theta - rows.yaw[prev]
            c, s = math.cos(rel), math.sin(rel)
            sx, sy = c * dx - s * dy, s * dx + c * dy
            if cfg.root_inertia:
                cl, sl = math.cos(theta), math.sin(theta)
                lx, ly = cl * sx + sl * sy, -sl * sx + cl * sy  # heading frame
                if jumped:
                    off_x, off_y = step_x - lx, step_y - ly
                k = math.exp(-math.log(2.0) * (t - last_jump) / cfg.blend_halflife)
                lx, ly = lx + off_x * k, ly + off_y * k
                step_x, step_y = lx, ly
                sx, sy = cl * lx - sl * ly, sl * lx + cl * ly
            theta_before = theta
            theta += _wrap(rows.yaw[i] - rows.yaw[prev])
            px += sx
            py += sy
            # correction toward the path, bounded by the clip's own motion
            ex, ey = cfg.correction_gain * (now[f][0] - px), cfg.correction_gain * (now[f][1] - py)
            # a standing pedestrian's root is not slid over its planted feet (it leaned up to 12 cm
            # past them, training/lab/LOG.md 2026-12-18); one too far from the path is walked there by the
            # pace band instead
            allowed = cfg.correction_fraction * math.hypot(sx, sy) + (0.0 if rows.standing[i] else cfg.correction_floor)
            n = math.hypot(ex, ey)
            k = 1.0 if n <= allowed else allowed / n
            px += ex * k
            py += ey * k
            ax, ay = ahead[f][0] - px, ahead[f][1] - py
            target = math.atan2(ay, ax) if math.hypot(ax, ay) > 0.25 else heading[f]
            theta = _wrap(theta + min(max(cfg.heading_gain * _wrap(target - theta), -max_turn), max_turn))
            if cfg.max_yaw_rate > 0:
                turn = _wrap(theta - theta_before)
                theta = _wrap(theta_before + min(max(turn, -max_yaw), max_yaw))
        index[f] = i
        root_xy[f] = (px, py)
        yaw[f] = theta
        since[f] = t - last_jump
        offset_id[f] = len(offsets) - 1
    return Playback(np.array(index, dtype=np.int64), np.array(root_xy), np.array(yaw), np.array(since),
                    np.array(offset_id, dtype=np.int64), np.stack(offsets), np.array(z_offsets))  # fmt: skip


def _each(fn: Callable[..., float], *arrays: np.ndarray) -> np.ndarray:
    """``fn`` (a ``math`` function) of each element: the very numbers of the per-pedestrian loop's floats.

    numpy's ``exp``, ``hypot`` and ``arctan2`` differ from ``math``'s in the last bit for a few
    per cent of inputs, and a last bit can change a search's pick further on.
    """
    shape = np.shape(arrays[0])
    return np.array(list(map(fn, *(np.ravel(a).tolist() for a in arrays))), dtype=np.float64).reshape(shape)


@numba.njit(cache=True, nogil=True)
def _libm(op: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """cos, sin, exp (``op`` 0-2) of ``a`` or atan2 (3) of ``a``, ``b``, element by element: the C library's.

    Python's ``math.cos``, ``sin``, ``exp`` and ``atan2`` are the C library's too (the same bits,
    tested); its ``hypot`` is its own, and goes through ``_each``.
    """
    out = np.empty(a.shape)
    for k in range(a.size):
        x = a.flat[k]
        out.flat[k] = math.cos(x) if op == 0 else math.sin(x) if op == 1 else math.exp(x) if op == 2 else \
            math.atan2(x, b.flat[k])
    return out


def _cos(a: np.ndarray) -> np.ndarray:
    return _libm(0, np.asarray(a, dtype=np.float64), _NONE)


def _sin(a: np.ndarray) -> np.ndarray:
    return _libm(1, np.asarray(a, dtype=np.float64), _NONE)


def _exp(a: np.ndarray) -> np.ndarray:
    return _libm(2, np.asarray(a, dtype=np.float64), _NONE)


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return _libm(3, np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))


_NONE = np.zeros(0)


def _wrap_many(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi  # the same numbers as ``_wrap`` (float % and numpy's agree)


def run_matching_many(trajs: list[Trajectory], db: MotionDatabase, cfg: PlannerConfig, n_frames: list[int],
                      start_times: list[float]) -> list[Playback]:  # fmt: skip
    """``run_matching`` of many paths at once: the same loop, one step of every path per array operation.

    A crowd's plans (``planner.plan_many``): the per-frame bookkeeping of ``run_matching`` costs
    ~30-50 µs of Python per frame and path; here each frame of N paths is some fifty numpy calls on
    ``(N,)`` arrays, and the searches of a frame are one tree query. The decisions and numbers are
    those of ``run_matching`` path by path, exactly (``math`` where it uses ``math``; tested).
    """
    n = len(trajs)
    if n == 0:
        return []
    dt = 1.0 / cv.CONTROL_HZ
    total = max(n_frames)
    paths = []
    for traj, frames, start in zip(trajs, n_frames, start_times, strict=True):
        paths.append(_PathSamples.followed(traj, cfg, frames, start))

    def stacked(name: str) -> np.ndarray:  # (N, total, ...): each path held at its last frame
        out = []
        for path, frames in zip(paths, n_frames, strict=True):
            a = getattr(path, name)
            out.append(np.concatenate([a, np.repeat(a[-1:], total - frames, axis=0)]) if frames < total else a)
        return np.stack(out)

    now, ahead, heading, future = stacked("now"), stacked("ahead"), stacked("heading"), stacked("future")
    future_heading, pace = stacked("future_heading"), stacked("pace")
    starts = np.array(start_times, dtype=np.float64)
    frames_of = np.array(n_frames)
    slack_a = cfg.speed_gate_slack * np.array(PACE_HORIZONS) / PACE_HORIZONS[-1]
    still_slack_a = STILL_SLACK * np.array(PACE_HORIZONS) / PACE_HORIZONS[-1]
    catch_up = np.array([min(h / HORIZONS[0], 1.0) for h in PACE_HORIZONS])
    still = np.linalg.norm(pace[:, :, -1] - now, axis=2) < STILL_PATH  # (N, total)
    gate = cfg.speed_gate
    keep = gate * cfg.speed_gate_keep
    has_next, segment, future_dist = db.has_next, db.segment, db.future_dist
    root_x, root_y, root_z, db_yaw = db.root_pos[:, 0], db.root_pos[:, 1], db.root_pos[:, 2], db.yaw
    standing = np.array(db.rows.standing)
    last_frame = db.num_frames - 1

    def pace_want(f: int, px: np.ndarray, py: np.ndarray) -> np.ndarray:  # (N, P), as ``run_matching``'s
        nx, ny = now[:, f, 0:1], now[:, f, 1:2]
        pf = pace[:, f]
        return _each(math.hypot, pf[..., 0] - nx + catch_up * (nx - px[:, None]),
                     pf[..., 1] - ny + catch_up * (ny - py[:, None]))  # fmt: skip

    def pace_band(f: int, rows: np.ndarray, want: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if gate <= 0:
            return np.full((len(rows), len(PACE_HORIZONS)), -np.inf), np.full((len(rows), len(PACE_HORIZONS)), np.inf)
        w = want[rows]
        return gate * w - slack_a, w / gate + np.where(still[rows, f, None], still_slack_a, slack_a)

    def query(rows: np.ndarray, frames: np.ndarray, f: int, px: np.ndarray, py: np.ndarray,
              theta: np.ndarray) -> np.ndarray:  # fmt: skip
        out = db.features[frames] * db.scale
        c, s = _cos(-theta[rows]), _sin(-theta[rows])
        d = future[rows, f] - np.stack([px[rows], py[rows]], axis=1)[:, None]
        h = len(HORIZONS)
        out[:, 0 : 2 * h : 2] = c[:, None] * d[..., 0] - s[:, None] * d[..., 1]
        out[:, 1 : 2 * h : 2] = s[:, None] * d[..., 0] + c[:, None] * d[..., 1]
        yaw_d = future_heading[rows, f] - theta[rows, None]
        out[:, 2 * h : 4 * h : 2] = np.cos(yaw_d)
        out[:, 2 * h + 1 : 4 * h : 2] = np.sin(yaw_d)
        return out

    px, py = now[:, 0, 0].copy(), now[:, 0, 1].copy()
    theta = heading[:, 0].copy()
    everyone = np.arange(n)
    i = np.zeros(n, dtype=np.int64)
    q0 = query(everyone, np.full(n, int(db.tree_index[0])), 0, px, py, theta)
    want0 = pace_want(0, px, py)
    for k in range(n):  # the first frame, path by path (once per plan)
        if still[k, 0]:
            lo, hi = pace_band(0, np.array([k]), want0)
            i[k] = db.query_start(q0[k], lo[0], hi[0])
        else:
            i[k] = db.query(q0[k])[0]
    index = np.zeros((n, total), dtype=np.int64)
    root_xy = np.zeros((n, total, 2))
    yaw = np.zeros((n, total))
    since = np.zeros((n, total))
    offset_id = np.zeros((n, total), dtype=np.int64)
    ident = rot.quat_identity((cv.NUM_BODIES,))
    offsets: list[list[np.ndarray]] = [[ident] for _ in range(n)]
    z_offsets: list[list[float]] = [[0.0] for _ in range(n)]
    last_offset = np.broadcast_to(ident, (n, cv.NUM_BODIES, 4)).copy()
    last_z = np.zeros(n)
    n_offsets = np.ones(n, dtype=np.int64)
    last_jump, last_jump_f = np.zeros(n), np.zeros(n, dtype=np.int64)
    step_x, step_y = np.zeros(n), np.zeros(n)
    off_x, off_y = np.zeros(n), np.zeros(n)
    max_turn = cfg.max_turn_rate * dt
    max_yaw = cfg.max_yaw_rate * dt
    decay, decay_np = -math.log(2.0), -np.log(2.0)  # as ``run_matching`` and ``_decay`` write them
    for f in range(total):
        t = starts + f * dt
        if f > 0:
            step_ok = has_next[i]
            nxt_i = np.minimum(i + 1, last_frame)
            off_pace = np.zeros(n, dtype=bool)
            want = None
            if gate > 0:
                want = pace_want(f, px, py)
                check = step_ok & (f - last_jump_f >= cfg.min_jump)
                nxt = future_dist[nxt_i]
                inside = ((keep * want - slack_a <= nxt) & (nxt <= want / keep + slack_a)).all(axis=1)
                off_pace = check & ~inside
            jumped = np.zeros(n, dtype=bool)
            search = ~step_ok | off_pace if f % cfg.search_every else np.ones(n, dtype=bool)
            rows = np.flatnonzero(search & (f < frames_of))  # a path past its last frame is only carried along
            if len(rows):
                shown_i = np.where(step_ok[rows], nxt_i[rows], i[rows])
                q = query(rows, shown_i, f, px, py, theta)
                if gate > 0:
                    j, best = db.query_within_many(q, *pace_band(f, rows, want))
                else:
                    j, best = db.query_many(q)
                i_r = i[rows]
                same = (segment[j] == segment[i_r]) & (np.abs(j - (i_r + 1)) < cfg.min_jump)
                worth = ~step_ok[rows] | off_pace[rows]
                for r in np.flatnonzero(~worth):  # ``db.distance``'s own norm, row by row (the same sums)
                    worth[r] = best[r] < db.distance(q[r], int(i_r[r]) + 1) - cfg.switch_margin
                go = worth & ~same
                if go.any():
                    g = rows[go]
                    j_g, i_g = j[go], i[g]
                    w = np.exp(decay_np * np.repeat(since[g, f - 1, None], cv.NUM_BODIES, 1) / cfg.blend_halflife)
                    shown = _pose_with_offset(last_offset[g], _detilt(db, i_g), w)
                    new = rot.quat_mul(shown, rot.quat_conjugate(_detilt(db, j_g)))
                    z_new = root_z[i_g] + last_z[g] * w[:, 0] - root_z[j_g]
                    for k, ped in enumerate(g.tolist()):
                        offsets[ped].append(new[k])
                        z_offsets[ped].append(float(z_new[k]))
                    last_offset[g], last_z[g] = new, z_new
                    n_offsets[g] += 1
                    last_jump[g], last_jump_f[g] = t[g], f
                    i[g] = j_g
                    jumped[g] = True
            i = np.where(jumped, i, np.minimum(i + 1, last_frame))  # (the last frame: only a finished path's)
            # root motion of the clip, in the character's heading frame
            before = i - 1
            prev = np.where(has_next[before] & (segment[before] == segment[i]), before, i)
            dx, dy = root_x[i] - root_x[prev], root_y[i] - root_y[prev]
            rel = theta - db_yaw[prev]
            c, s = _cos(rel), _sin(rel)
            sx, sy = c * dx - s * dy, s * dx + c * dy
            if cfg.root_inertia:
                cl, sl = _cos(theta), _sin(theta)
                lx, ly = cl * sx + sl * sy, -sl * sx + cl * sy
                off_x = np.where(jumped, step_x - lx, off_x)
                off_y = np.where(jumped, step_y - ly, off_y)
                k = _exp(decay * (t - last_jump) / cfg.blend_halflife)
                lx, ly = lx + off_x * k, ly + off_y * k
                step_x, step_y = lx, ly
                sx, sy = cl * lx - sl * ly, sl * lx + cl * ly
            theta_before = theta
            theta = theta + _wrap_many(db_yaw[i] - db_yaw[prev])
            px = px + sx
            py = py + sy
            ex, ey = cfg.correction_gain * (now[:, f, 0] - px), cfg.correction_gain * (now[:, f, 1] - py)
            allowed = cfg.correction_fraction * _each(math.hypot, sx, sy) + np.where(standing[i], 0.0,
                                                                                    cfg.correction_floor)  # fmt: skip
            norm = _each(math.hypot, ex, ey)
            with np.errstate(divide="ignore", invalid="ignore"):
                k = np.where(norm <= allowed, 1.0, allowed / norm)
            px = px + ex * k
            py = py + ey * k
            ax, ay = ahead[:, f, 0] - px, ahead[:, f, 1] - py
            target = np.where(_each(math.hypot, ax, ay) > 0.25, _atan2(ay, ax), heading[:, f])
            turn = np.minimum(np.maximum(cfg.heading_gain * _wrap_many(target - theta), -max_turn), max_turn)
            theta = _wrap_many(theta + turn)
            if cfg.max_yaw_rate > 0:
                turned = _wrap_many(theta - theta_before)
                theta = _wrap_many(theta_before + np.minimum(np.maximum(turned, -max_yaw), max_yaw))
        index[:, f] = i
        root_xy[:, f, 0], root_xy[:, f, 1] = px, py
        yaw[:, f] = theta
        since[:, f] = t - last_jump
        offset_id[:, f] = n_offsets - 1
    return [Playback(index[k, :m], root_xy[k, :m], yaw[k, :m], since[k, :m], offset_id[k, :m], np.stack(offsets[k]),
                     np.array(z_offsets[k])) for k, m in enumerate(n_frames)]  # fmt: skip


def assemble(db: MotionDatabase, play: Playback, cfg: PlannerConfig) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations ``(T, 24, 4)`` and root positions ``(T, 3)`` from the playback decisions."""
    i = play.index
    base = _detilt(db, i)
    w = _decay(cfg.blend_halflife, play.since)
    local = _pose_with_offset(play.offsets[play.offset_id], base, np.repeat(w[:, None], cv.NUM_BODIES, 1))
    local[:, 0] = rot.quat_mul(rot.quat_from_heading(play.yaw), local[:, 0])
    z = db.root_pos[i, 2] + play.z_offsets[play.offset_id] * w
    return local, np.concatenate([play.root_xy, z[:, None]], axis=1)


def plan_frames(length: Trajectory | float) -> int:
    """Frames of a plan ``length`` seconds long, or of a path's plan of the default length (its duration + 1 s)."""
    seconds = length.duration + 1.0 if isinstance(length, Trajectory) else float(length)
    return max(round(seconds * cv.CONTROL_HZ) + 1, 2)


def plan_locomotion(
    traj: Trajectory,
    duration: float | None = None,
    start_time: float | None = None,
    config: PlannerConfig = PlannerConfig(),
    database: MotionDatabase | None = None,
    height_fn: HeightFn | None = None,
) -> tuple[np.ndarray, np.ndarray, Playback]:
    """Plan full-body locomotion along ``traj`` (flat ground).

    Args:
        traj: the path.
        duration: seconds to plan (default: the trajectory's duration plus 1 s to settle).
        start_time: trajectory time of the first frame (default: its first time).
        config: planner settings.
        database: motion database (default: the shipped locomotion of ``config.styles``).
        height_fn: terrain height function (None: flat ground at z = 0).

    Returns:
        ``(local_rot (T, 24, 4), root_pos (T, 3), playback)`` at 30 fps.
    """
    db = database or default_database(tuple(config.styles))
    t0 = float(traj.times[0]) if start_time is None else float(start_time)
    n = plan_frames(traj if duration is None else float(duration))
    play = run_matching(traj, db, config, n, t0)
    return (*_posed(db, play, config, height_fn), play)


def plan_locomotion_many(trajs: list[Trajectory], config: PlannerConfig = PlannerConfig(),
                         database: MotionDatabase | None = None,
                         height_fn: HeightFn | None = None,
                         ) -> list[tuple[np.ndarray, np.ndarray, Playback]]:  # fmt: skip
    """``plan_locomotion`` of each of ``trajs`` (default duration and start), matched all at once.

    The same plans as one call each (``run_matching_many``), at less than half the matching's cost
    from a few dozen paths on.
    """
    db = database or default_database(tuple(config.styles))
    starts = [float(t.times[0]) for t in trajs]
    frames = [plan_frames(t) for t in trajs]
    plays = run_matching_many(trajs, db, config, frames, starts)
    return [(*_posed(db, play, config, height_fn), play) for play in plays]


def _posed(db: MotionDatabase, play: Playback, config: PlannerConfig,
           height_fn: HeightFn | None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The poses of a playback (``assemble``), feet pinned and put on the terrain (``place_feet``)."""
    local, root = assemble(db, play, config)
    if config.foot_lock:
        clearance = db.sole_clearance[play.index]
        lock = FootLockConfig(hold_heading=config.hold_foot_heading, footprint=config.footprint_support)
        local, root = place_feet(local, root, db.contacts[play.index], height_fn, lock, clearance=clearance)
    elif height_fn is not None:
        local, root = place_feet(local, root, None, height_fn, FootLockConfig(footprint=config.footprint_support))
    return local, root
