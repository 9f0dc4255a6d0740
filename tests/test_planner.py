import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.motion.skeleton import default_skeleton, forward_kinematics, sole_positions
from pacer_plus_core.planner import PlannerConfig, evaluate_plan, plan
from pacer_plus_core.planner.database import default_database
from pacer_plus_core.trajectory import SamplerConfig, Trajectory, TrajectoryError, sample_trajectory

POP_BOUND = 2000.0
"""rad/s^2: largest joint angular acceleration allowed in a plan. The knee flips of a bad IK
root measured ~5000; the noisiest source clip (CMU 007_07's toe) reaches ~2200 in the library."""


@pytest.fixture(scope="module")
def db():
    return default_database()


def _root_speed(result):
    return np.linalg.norm(np.diff(result.reference.root_pos[:, :2], axis=0), axis=1) * cv.CONTROL_HZ


def test_random_trajectories_are_followed_without_pops(db):
    errs = []
    for seed in range(5):
        traj = sample_trajectory(np.random.default_rng(seed), SamplerConfig(duration=15.0))
        r = plan(traj, database=db)
        e = evaluate_plan(r, db)
        errs.append(e["root_error_mean_m"])
        assert e["max_joint_ang_acc_rad_s2"] < POP_BOUND
        assert e["root_error_max_m"] < 0.6
    assert np.mean(errs) <= 0.10


def test_skating_on_the_benchmark_trajectories(db):
    """The issue's check: 20 seeded 20 s paths, planned skating <= 1.5x the source clips' (1.46 measured)."""
    planned = source = 0.0
    errs = []
    for seed in range(20):
        r = plan(sample_trajectory(np.random.default_rng(seed), SamplerConfig(duration=20.0)), database=db)
        e = evaluate_plan(r, db)
        planned += e["foot_skating"]
        source += e["source_foot_skating"]
        errs.append(e["root_error_mean_m"])
    assert planned / source <= 1.5
    assert np.mean(errs) <= 0.10


def test_sampler_is_seeded():
    a = sample_trajectory(np.random.default_rng(3))
    b = sample_trajectory(np.random.default_rng(3))
    np.testing.assert_array_equal(a.points, b.points)
    assert a.duration >= 20.0


def test_stop_and_go(db):
    traj = Trajectory.from_waypoints([[0, 0], [4, 0], [4, 0], [8, 0]], times=[0, 3.5, 7.5, 11.0])
    r = plan(traj, database=db)
    speed = _root_speed(r)
    t = r.times[1:]
    assert np.median(speed[(t > 5.0) & (t < 7.0)]) < 0.15  # standing during the stop
    assert np.median(speed[(t > 8.5) & (t < 10.5)]) > 0.8  # walking again: no freeze
    pos, _ = forward_kinematics(r.reference.local_rot, r.reference.root_pos)
    stop = (r.times > 5.0) & (r.times < 7.0)
    ankles = pos[:, [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]], :2]
    planted = db.contacts[r.playback.index][..., 0]  # ankle planted in the source frame
    step = np.linalg.norm(np.diff(ankles, axis=0), axis=-1)
    both = planted[1:] & planted[:-1] & stop[1:, None]
    assert both.sum() > 20 and step[both].mean() < 0.005  # planted feet stay put while standing
    assert evaluate_plan(r, db)["root_error_mean_m"] < 0.15


def test_u_turn(db):
    traj = Trajectory.from_waypoints([[0, 0], [5, 0], [0, 0]], speed=1.2)
    r = plan(traj, database=db)
    e = evaluate_plan(r, db)
    assert e["root_error_mean_m"] < 0.15 and e["max_joint_ang_acc_rad_s2"] < POP_BOUND
    from pacer_plus_core import rotations as rot

    yaw = rot.heading_angle(r.reference.local_rot[:, 0])
    assert abs(np.cos(yaw[(r.times > 1.0) & (r.times < 3.0)])).min() > 0.5
    assert np.cos(yaw[(r.times > 5.5) & (r.times < 7.5)]).max() < -0.5  # walking back along -x


def test_speed_changes(db):
    traj = Trajectory.from_waypoints([[0, 0], [6, 0], [18, 0]], speed=[0.7, 1.6])
    r = plan(traj, database=db)
    speed = _root_speed(r)
    t = r.times[1:]
    slow, fast = np.median(speed[(t > 2) & (t < 7)]), np.median(speed[(t > 11) & (t < 14)])
    assert slow == pytest.approx(0.7, rel=0.3) and fast == pytest.approx(1.6, rel=0.25)


def test_degenerate_inputs():
    still = plan(Trajectory.from_waypoints([[2.0, 1.0]]), duration=3.0)
    assert np.linalg.norm(still.reference.root_pos[:, :2] - [2.0, 1.0], axis=1).max() < 0.3
    dup = Trajectory.from_waypoints([[0, 0], [0, 0], [3, 0], [3, 0]], speed=1.0)
    assert len(dup.points) == 2  # repeated points dropped
    fast = Trajectory.from_waypoints([[0, 0], [10, 0]], speed=9.0)
    assert fast.duration == pytest.approx(10 / 2.5)  # documented clamp to 2.5 m/s
    with pytest.raises(TrajectoryError, match="NaN"):
        Trajectory.from_waypoints([[0, 0], [np.nan, 1]])
    with pytest.raises(TrajectoryError, match="beyond"):
        Trajectory.from_waypoints([[0, 0], [1e7, 0]])
    with pytest.raises(TrajectoryError, match="N >= 1"):
        Trajectory.from_waypoints(np.zeros((0, 2)))
    with pytest.raises(TrajectoryError, match="positive"):
        Trajectory.from_waypoints([[0, 0], [1, 0]], speed=-1.0)


def test_content_is_composited_on_its_joints_only(db):
    traj = Trajectory.from_waypoints([[0, 0], [10, 0]], speed=1.3)
    wave = gesture_clips()["wave_right"]
    base = plan(traj, database=db)
    r = plan(traj, content=wave, content_start=1.0, database=db)
    arm = [cv.BODY_INDEX[n] for n in cv.BODY_PART_BODIES[cv.BodyPart.RIGHT_ARM]]
    others = [i for i in range(24) if i not in arm]
    np.testing.assert_allclose(r.reference.local_rot[:, others], base.reference.local_rot[:, others])
    full = r.content_weight > 0.999
    assert full.sum() > 30
    k = np.rint((r.times[full] - 1.0) * wave.fps).astype(int)
    np.testing.assert_allclose(np.abs(np.sum(r.reference.local_rot[full][:, arm] * wave.local_rot[k][:, arm], -1)),
                               1.0, atol=1e-6)  # fmt: skip
    assert r.content_mask[full][:, arm].all() and not r.content_mask[:, others].any()
    assert not r.content_mask[r.times < 0.9].any()
    np.testing.assert_array_equal(r.reference.mask, r.content_mask)


def test_feet_land_on_a_curb(db):
    def curb(xy):
        return np.where(np.asarray(xy)[..., 0] > 4.0, 0.15, 0.0)

    traj = Trajectory.from_waypoints([[0, 0], [8, 0]], speed=1.2)
    r = plan(traj, height_fn=curb, database=db)
    root = r.reference.root_pos
    after = r.times > 5.5
    assert np.median(root[after, 2]) - np.median(root[r.times < 2.5, 2]) == pytest.approx(0.15, abs=0.03)
    pos, grot = forward_kinematics(r.reference.local_rot, root)
    soles = sole_positions(pos, grot)
    rel = soles[..., 2] - curb(soles[..., :2])
    lowest = rel.min(axis=1)
    assert np.percentile(lowest, 50) == pytest.approx(0.0, abs=0.015)  # standing on whatever is under it
    assert np.percentile(lowest, 5) > -0.03  # no foot sinks into the curb


@pytest.mark.parametrize("speed", [0.7, 1.6])
def test_swing_feet_clear_a_curb_edge(db, speed):
    """Feet stand on the highest terrain under their soles: no toe inside the curb, no ankle jump."""

    def curb(xy):
        return np.where(np.asarray(xy)[..., 0] > 4.0, 0.15, 0.0)

    traj = Trajectory.from_waypoints([[0, 0], [8, 0]], speed=speed)
    out = {}
    for footprint in (True, False):
        r = plan(traj, height_fn=curb, database=db, config=PlannerConfig(footprint_support=footprint))
        pos, grot = forward_kinematics(r.reference.local_rot, r.reference.root_pos)
        soles = sole_positions(pos, grot)
        ankles = pos[:, [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]], 2]
        out[footprint] = (-(soles[..., 2] - curb(soles[..., :2])).min(), np.abs(np.diff(ankles, axis=0)).max())
    deepest, jump = out[True]
    assert deepest < 0.03  # measured 3-29 mm (a trailing leg at full reach); under the ankle only: 92-102 mm
    assert jump < 0.08  # m per frame; under the ankle only the swing ankle jumped the curb's 0.15 m at once
    assert out[False][0] > 0.06 and out[False][1] > 0.12  # the old placement, for contrast


def test_planted_feet_keep_their_heading_on_a_curve(db):
    """With ``hold_foot_heading`` a planted foot does not pivot with the turning root (the hip twists)."""
    from pacer_plus_core import rotations as rot
    from pacer_plus_core.planner.planner import PlannerConfig

    a = np.linspace(0.0, 1.5 * np.pi, 40)
    traj = Trajectory.from_waypoints(np.stack([4.0 * np.sin(a), 4.0 - 4.0 * np.cos(a)], axis=1), speed=1.2)
    r = plan(traj, database=db, config=PlannerConfig(hold_foot_heading=True))
    pos, grot = forward_kinematics(r.reference.local_rot, r.reference.root_pos)
    feet = [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]]
    yaw = rot.heading_angle(grot[:, feet])
    turn = np.abs((np.diff(yaw, axis=0) + np.pi) % (2 * np.pi) - np.pi)
    planted = db.contacts[r.playback.index].any(axis=-1)
    both = planted[1:] & planted[:-1]
    root_turn = np.abs(np.diff(np.unwrap(rot.heading_angle(r.reference.local_rot[:, 0]))))
    assert both.sum() > 100 and root_turn[both.any(axis=1)].mean() > 0.005  # the body does turn in stance
    assert turn[both].max() < 1e-3
    # the ankles stay on their pins, and the knees still point over the feet (no twisted shank)
    knee_dir = pos[:, [cv.BODY_INDEX["L_Toe"], cv.BODY_INDEX["R_Toe"]], :2] - pos[:, feet, :2]
    shank = rot.quat_apply(grot[:, [cv.BODY_INDEX["L_Knee"], cv.BODY_INDEX["R_Knee"]]], np.array([1.0, 0.0, 0.0]))
    norms = np.linalg.norm(knee_dir, axis=-1) * np.linalg.norm(shank[..., :2], axis=-1)
    cos = np.sum(knee_dir * shank[..., :2], axis=-1) / norms
    assert np.median(cos[1:][both]) > 0.9


def _smoothed_speeds(r, traj):
    root = np.linalg.norm(np.diff(r.reference.root_pos[:, :2], axis=0), axis=1) * r.reference.fps
    path = np.linalg.norm(np.diff(traj.position(r.times), axis=0), axis=1) * r.reference.fps
    k = np.ones(9) / 9
    return np.convolve(root, k, mode="valid"), np.convolve(path, k, mode="valid")


def test_speed_gate_keeps_the_reference_on_the_paths_pace(db):
    """A walk clip's own pause is not played on a path that keeps walking (the root stopped, then lunged)."""
    from pacer_plus_core.evaluation import _trajectory, load_suite
    from pacer_plus_core.terrain import make_terrain

    case = next(c for c in load_suite("standard") if c.name == "flat_upper_phone")  # ~1.3 m/s throughout
    traj = _trajectory(case, make_terrain("flat"))
    slowest = {}
    for gate in (0.0, PlannerConfig().speed_gate):
        # on the raw path (the smoothed one slows into its 170° reversal, as a pedestrian does)
        r = plan(traj, database=db, duration=20.0,
                 config=PlannerConfig(speed_gate=gate, path_smoothing=0.0, root_inertia=False))  # fmt: skip
        root, path = _smoothed_speeds(r, traj)
        moving = path > 0.5
        slowest[gate] = float((root[moving] / path[moving]).min())
    assert slowest[0.0] < 0.15  # measured 0.08: the library's long walk 3 stops for ~0.5 s at frame 40
    assert slowest[PlannerConfig().speed_gate] > 0.3  # measured 0.39 (a brake after overshooting, not a stop)


def test_path_stops_are_still_followed(db):
    """The gate compares with the path's own pace: where the path stops, the reference stops."""
    traj = Trajectory(np.array([0.0, 4.0, 7.0, 11.0]), np.array([[0.0, 0.0], [4.8, 0.0], [4.8, 0.0], [9.6, 0.0]]))
    r = plan(traj, database=db)
    root, _ = _smoothed_speeds(r, traj)
    t = r.times[5:-4]
    assert np.median(root[(t > 5.2) & (t < 6.5)]) < 0.15  # standing during the stop
    assert np.median(root[(t > 1.0) & (t < 3.5)]) > 0.9 and np.median(root[(t > 8.0) & (t < 10.5)]) > 0.9
    err = np.linalg.norm(r.reference.root_pos[:, :2] - traj.position(r.times), axis=1)
    assert err.max() < 0.5


def test_no_sole_sinks_into_flat_ground(db):
    """After the legs are solved, soles more than 5 mm inside the ground are lifted out (heel strikes)."""
    traj = sample_trajectory(np.random.default_rng(3), SamplerConfig(duration=12.0))
    flat = lambda xy: np.zeros(np.shape(xy)[:-1])  # noqa: E731
    r = plan(traj, database=db, height_fn=flat)
    soles = sole_positions(*forward_kinematics(r.reference.local_rot, r.reference.root_pos))
    assert soles[..., 2].min() > -0.008


def test_yaw_rate_cap_walks_a_u_turn_as_an_arc(db):
    """``max_yaw_rate`` bounds the played heading's turn (clip turn plus correction; the pelvis
    still sways about it within a step); the turn still happens."""
    from pacer_plus_core import rotations as rot

    traj = Trajectory.from_waypoints([[0, 0], [5, 0], [0, 0]], speed=1.2)
    free = plan(traj, database=db)
    capped = plan(traj, database=db, config=PlannerConfig(max_yaw_rate=1.5))

    def rate(r):
        return np.abs(np.diff(np.unwrap(r.playback.yaw))) * cv.CONTROL_HZ

    assert rate(free).max() > 2.0  # the library's pivot turns faster than the cap
    assert rate(capped).max() <= 1.5 + 1e-6
    yaw = rot.heading_angle(capped.reference.local_rot[:, 0])
    assert np.cos(yaw[(capped.times > 6.0) & (capped.times < 7.5)]).max() < -0.5  # walking back along -x
    assert evaluate_plan(capped, db)["root_error_mean_m"] < 0.25


@pytest.mark.parametrize("speed", [0.6, 1.0, 1.4])
def test_a_pedestrian_that_stops_stands_on_both_feet(db, speed):
    """After a walk ends, both feet rest on the ground (before 2026-12-18 a pin made mid-blend held
    a standing foot 2-7 cm up, and a root too high for the blended legs kept the other one up)."""
    traj = Trajectory.from_waypoints([[-4, 0], [0, 0]], speed=speed)
    r = plan(traj, database=db, duration=4.0 / speed + 5.0)
    pos, grot = forward_kinematics(r.reference.local_rot, r.reference.root_pos)
    z = sole_positions(pos, grot)[..., 2]
    feet = default_skeleton().sole_foot
    last = slice(-90, None)  # the last 3 s: standing
    for f in (0, 1):
        lowest = z[last][:, feet == f].min(axis=1)
        assert lowest.max() < 0.005 and lowest.min() > -0.005, (f, lowest.max(), lowest.min())


def _pelvis_over_feet(clip) -> np.ndarray:
    """(T,) how far (m) a clip's pelvis is ahead of its ankles' midpoint, along its heading."""
    from pacer_plus_core import rotations as rot

    pos, grot = forward_kinematics(clip.local_rot, clip.root_pos)
    yaw = rot.heading_angle(grot[:, 0])
    mid = pos[:, [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]], :2].mean(axis=1) - pos[:, 0, :2]
    return -(np.cos(yaw) * mid[:, 0] + np.sin(yaw) * mid[:, 1])


def test_a_pedestrian_that_starts_standing_starts_in_the_idle_pose(db):
    """A one-point path plans a pedestrian standing from its first frame: the first frame is chosen
    on the path and pace alone (before 2026-12-18 it came from a walk frame's pose features, and a
    standing pedestrian started mid-stride at 1 m/s, then shuffled with a foot 24 cm up)."""
    traj = Trajectory(np.array([0.0]), np.array([[2.0, 1.0]]))
    r = plan(traj, database=db, duration=6.0)
    assert _root_speed(r).max() < 0.05
    pos, _ = forward_kinematics(r.reference.local_rot, r.reference.root_pos)
    ankles = pos[:, [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]], 2]
    assert ankles.max() - ankles.min() < 0.01  # no step


@pytest.mark.parametrize("speed", [0.6, 1.0, 1.4])
def test_a_stopped_pedestrian_stands_over_its_feet_and_stays_still(db, speed):
    """After a walk ends, the pelvis sits over the planted feet as in the idle clip (before session
    19 the walk's pins left it 10-12 cm further forward, a lean neither the PD nor the policy held),
    and the root does not creep or shuffle (a walk clip's own pause played at 0.1 m/s before)."""
    own = float(np.mean(_pelvis_over_feet(gesture_clips()["stand_idle"])))
    traj = Trajectory.from_waypoints([[-4, 0], [0, 0]], speed=speed)
    r = plan(traj, database=db, duration=4.0 / speed + 5.0)
    last = slice(-90, None)  # the last 3 s: standing
    ahead = _pelvis_over_feet(r.reference)[last]
    assert np.abs(ahead - own).max() < 0.02, (own, ahead.min(), ahead.max())
    assert _root_speed(r)[last].max() < 0.02
    err = np.linalg.norm(r.reference.root_pos[-1, :2] - traj.position(r.times[-1:])[0])
    assert err < 0.3  # still near where the path ends


def test_root_inertia_smooths_the_root_velocity_at_transitions(db):
    """With ``root_inertia`` the root's speed does not jump where a walk ends (it fell from 0.84 to
    0.23 m/s in one frame at a stop without it); the plan still stops where the path ends."""
    traj = Trajectory.from_waypoints([[-4, 0], [0, 0]], speed=1.0)

    def largest_jump(r):
        return np.abs(np.diff(_root_speed(r))).max()

    free = plan(traj, database=db, duration=9.0, config=PlannerConfig(root_inertia=False, path_smoothing=0.0))
    smooth = plan(traj, database=db, duration=9.0, config=PlannerConfig(root_inertia=True, path_smoothing=0.0))
    default = plan(traj, database=db, duration=9.0)  # with the smoothed path as well
    assert largest_jump(free) > 0.3  # measured 0.47
    assert largest_jump(smooth) < 0.7 * largest_jump(free)  # 0.30
    assert largest_jump(default) < 0.5 * largest_jump(free)  # 0.18
    for r in (smooth, default):
        assert np.linalg.norm(r.reference.root_pos[-1, :2]) < 0.3
        assert _root_speed(r)[-60:].max() < 0.02


def test_a_smoothed_path_keeps_straight_walks_and_bounds_corners_and_stops():
    """``Trajectory.smoothed``: a straight constant-speed stretch is unchanged (a moving start too),
    a stop decelerates at no more than ``|dv| / halfwidth``, a reversal is cut by at most
    ``0.30 * v * halfwidth`` and the path still ends where it ends."""
    w = 0.6
    stop = Trajectory.from_waypoints([[-4, 0], [0, 0]], speed=1.4)
    s = stop.smoothed(w)
    t = np.arange(0.0, 6.0, 1 / 120)
    straight = t < stop.times[-1] - w
    assert np.abs(s.position(t[straight]) - stop.position(t[straight])).max() < 1e-6
    speed = np.linalg.norm(s.velocity(t[::2] + 1 / 120), axis=1)  # the middle of each 60 Hz segment
    assert speed[0] == pytest.approx(1.4, abs=1e-6)  # a moving path starts moving
    assert np.abs(np.diff(speed)).max() * 60 <= 1.4 / w * 1.05
    assert np.abs(np.diff(np.linalg.norm(stop.velocity(t), axis=1))).max() * 120 > 100  # the raw path: one instant
    assert np.linalg.norm(s.position(stop.times[-1] + w)) < 1e-6
    back = Trajectory.from_waypoints([[-4, 0], [0, 0], [-4, 0]], speed=1.3)
    d = np.linalg.norm(back.smoothed(w).position(t) - back.position(t), axis=1)
    assert 0.2 < d.max() <= 0.30 * 1.3 * w + 0.01
    standing = Trajectory(np.array([0.0, 2.0, 5.0]), np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 0.0]]))
    early = np.arange(0.0, 2.0 - w, 0.05)
    assert np.abs(standing.smoothed(w).position(early)).max() < 1e-9  # a standing start stays put
    assert stop.smoothed(w, span=(1.0, 2.0)).position(1.5) == pytest.approx(s.position(1.5))  # a piece only
    assert stop.smoothed(0.0) is stop
    one = Trajectory.from_waypoints([[1.0, 2.0]])
    assert one.smoothed(w) is one


def test_path_smoothing_takes_a_reversal_without_the_lunge():
    """The standard suite's phone case reverses its path by ~170° in one instant at 1.3 m/s: on the raw
    path the root falls 0.42 m behind (the suite ends a case at 0.5 m) and catches up at up to twice
    the path's speed; with ``path_smoothing`` it stays nearer the path and runs slower."""
    from pacer_plus_core.evaluation import load_suite, plan_case

    case = next(c for c in load_suite("standard") if c.name == "flat_upper_phone")

    def worst(cfg):
        r = plan_case(case, cfg)[3]
        pace = np.linalg.norm(r.trajectory.velocity(r.times[:-1]), axis=1)
        return evaluate_plan(r)["root_error_max_m"], (_root_speed(r) - pace).max()

    raw_err, raw_over = worst(PlannerConfig(path_smoothing=0.0, root_inertia=False))
    err, over = worst(PlannerConfig(path_smoothing=0.6, root_inertia=False))
    assert raw_err > 0.38 and raw_over > 0.9
    assert err < raw_err - 0.1 and over < raw_over - 0.3


def test_walks_whose_feet_sit_high_still_plant_them(db):
    """Stance feet are labelled planted against the clip's own resting height: retargeted walks with
    their feet 1-2 cm above the standing skeleton's were labelled planted in 2-17 % of frames (CMU
    06_01: 2 %), so the foot lock let their stance feet slide; a slow walk's plan slid 12.4 mm/frame."""
    from pacer_plus_core.motion.library import shipped_library
    from pacer_plus_core.planner.database import planted_joints

    lib = shipped_library()
    for name in ("cmu_005_01_walk", "cmu_006_01_walk", "dm_long_walk2", "dm_stealthy_walk"):
        assert planted_joints(lib[name])[:, :, 0].mean() > 0.25, name  # ankles, both feet
    r = plan(Trajectory.from_waypoints([[0, 0], [6, 0]], speed=0.6), database=db)
    assert evaluate_plan(r, db)["foot_skating"] < 9.0  # measured 7.1 (12.4 before)


def test_the_database_cache_gives_the_database_it_was_built_from(tmp_path, monkeypatch):
    """A database loaded from the cache has the built one's arrays, names and search results; a cache
    that cannot be read is rebuilt; ``off`` keeps nothing."""
    from pacer_plus_core.planner import database as dbm

    monkeypatch.setenv(dbm.CACHE_ENV, str(tmp_path))
    styles = ("idle", "walk")
    path = dbm._cache_path(styles)
    assert path.parent == tmp_path and not path.exists()
    built = dbm._database_for.__wrapped__(styles)
    assert path.exists()
    loaded = dbm._load(path)
    for name in dbm._ARRAYS:
        assert np.array_equal(getattr(built, name), getattr(loaded, name)), name
    assert loaded.names == built.names
    q = built.features[built.tree_index[7]] * built.scale + 0.01
    assert built.query(q) == loaded.query(q)
    path.write_bytes(b"not a zip")
    assert dbm._load(path) is None
    again = dbm._database_for.__wrapped__(styles)  # rebuilt, and written again
    assert np.array_equal(again.features, built.features) and dbm._load(path) is not None
    monkeypatch.setenv(dbm.CACHE_ENV, "off")
    assert dbm._cache_path(styles) is None


CROWD_CONFIGS = [PlannerConfig(), PlannerConfig(speed_gate=0.0, root_inertia=False), PlannerConfig(max_yaw_rate=2.0)]


@pytest.mark.parametrize("config", CROWD_CONFIGS, ids=["default", "no_gate", "yaw_cap"])
def test_a_crowd_planned_at_once_gets_the_plans_of_one_by_one(db, config):
    """``plan_many`` (one matching loop for all paths) makes exactly the plans ``plan`` makes one by one:
    paths of different lengths, one that stands still, one starting late, on the curb terrain."""
    from pacer_plus_core.planner import plan_many
    from pacer_plus_core.terrain import make_terrain
    from pacer_plus_core.trajectory import sample_trajectory_on

    terrain = make_terrain("curb", seed=0, size=20.0)
    rng = np.random.default_rng(5)
    trajs = [sample_trajectory_on(rng, terrain, SamplerConfig(duration=d)) for d in (12.0, 4.0, 9.0, 2.5, 12.0, 7.0)]
    trajs.append(Trajectory(np.array([0.0]), np.array([[2.0, 1.0]])))
    late = sample_trajectory_on(rng, terrain, SamplerConfig(duration=6.0))
    trajs.append(Trajectory(late.times + 3.7, late.points))
    many = plan_many(trajs, height_fn=terrain, config=config, database=db)
    for traj, got in zip(trajs, many, strict=True):
        want = plan(traj, height_fn=terrain, config=config, database=db)
        assert got.start_time == want.start_time
        for name in ("index", "root_xy", "yaw", "since", "offset_id", "offsets", "z_offsets"):
            np.testing.assert_array_equal(getattr(got.playback, name), getattr(want.playback, name), err_msg=name)
        np.testing.assert_array_equal(got.reference.local_rot, want.reference.local_rot)
        np.testing.assert_array_equal(got.reference.root_pos, want.reference.root_pos)
        np.testing.assert_array_equal(got.content_mask, want.content_mask)
    assert plan_many([], height_fn=terrain, database=db) == []
