import dataclasses

import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.layout import height_map_points, observation_layout, observation_size
from pacer_plus_core.env.observations import BodyState, compute_observations, previous_poses
from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
from pacer_plus_core.env.references import build_pool
from pacer_plus_core.env.rewards import RewardConfig, Termination, TerminationConfig, reward_terms, terminations
from pacer_plus_core.terrain import Terrain, make_terrain


def _plane(a=0.05, b=-0.03):
    x = np.arange(201) * 0.1 - 10.0
    gx, gy = np.meshgrid(x, x)
    h = a * gx + b * gy
    return Terrain(h - h.min(), 0.1, (-10.0, -10.0), np.ones_like(h, dtype=bool))


def _state(rng, n=3, shift=(0.0, 0.0)):
    pos = rng.normal(scale=0.3, size=(n, 24, 3)) + np.array([*shift, 1.0])
    q = rot.quat_normalize(rng.normal(size=(n, 24, 4)))
    return BodyState(pos, q, rng.normal(size=(n, 24, 3)), rng.normal(size=(n, 24, 3)))


def _transform(s: BodyState, yaw, t):
    q = rot.quat_from_heading(np.full(s.pos.shape[:2], yaw))
    return BodyState(rot.quat_apply(q, s.pos) + t, rot.quat_mul(q, s.rot), rot.quat_apply(q, s.vel),
                     rot.quat_apply(q, s.angvel))  # fmt: skip


def test_layout_dimensions():
    lay = observation_layout(True)
    assert observation_size(True) == 1594 and observation_size(False) == 1378
    assert lay["body_pos"].size == 69 and lay["traj"].size == 20 and lay["height_map"].size == 400
    assert lay["mask"].size == 24 and lay["prior_drot"].slice.stop == 1594
    starts = [b.start for b in lay.values()]
    assert starts == sorted(starts) and starts[0] == 0
    assert height_map_points().shape == (400, 2)


def test_observation_is_heading_invariant():
    rng = np.random.default_rng(0)
    flat = Terrain(np.zeros((201, 201)), 0.1, (-10.0, -10.0), np.ones((201, 201), dtype=bool))
    sim, ref = _state(rng), _state(rng)
    mask = rng.random((3, 24)) < 0.5
    fut = rng.normal(size=(3, 10, 2))
    a = compute_observations(sim, ref, mask, fut, flat, prior=ref)
    yaw, t = 1.1, np.array([2.0, -3.0, 0.0])
    q = rot.quat_from_heading(np.full((3, 10), yaw))
    fut2 = rot.quat_apply(q, np.concatenate([fut, np.zeros((3, 10, 1))], -1))[..., :2] + t[:2]
    ref2 = _transform(ref, yaw, t)
    b = compute_observations(_transform(sim, yaw, t), ref2, mask, fut2, flat, prior=ref2)
    np.testing.assert_allclose(a, b, atol=1e-5)


def test_masked_out_bodies_contribute_nothing():
    rng = np.random.default_rng(1)
    sim, ref = _state(rng), _state(rng)
    mask = np.zeros((3, 24), dtype=bool)
    mask[:, cv.BODY_INDEX["R_Elbow"]] = True
    other = _state(rng)
    ref2 = BodyState(*(np.where(mask[..., None], getattr(ref, f), getattr(other, f))
                       for f in ("pos", "rot", "vel", "angvel")))  # fmt: skip
    flat = make_terrain("flat")
    fut = np.zeros((3, 10, 2))
    a = compute_observations(sim, ref, mask, fut, flat)
    b = compute_observations(sim, ref2, mask, fut, flat)
    np.testing.assert_array_equal(a, b)
    cfg, z = RewardConfig(), np.zeros((3, 69))
    ra = reward_terms(sim, ref, sim, mask, sim.pos[:, 0, :2], z, z, np.zeros(3), cfg)
    rb = reward_terms(sim, ref2, sim, mask, sim.pos[:, 0, :2], z, z, np.zeros(3), cfg)
    for k in ("jpos", "jrot", "jvel", "javel", "motion", "total"):
        np.testing.assert_array_equal(ra[k], rb[k])


def test_reward_is_maximal_at_zero_error():
    rng = np.random.default_rng(2)
    sim = _state(rng)
    mask = np.ones((3, 24), dtype=bool)
    cfg, z = RewardConfig(), np.zeros((3, 69))
    best = reward_terms(sim, sim, sim, mask, sim.pos[:, 0, :2], z, z, np.zeros(3), cfg)
    for k in ("traj", "jpos", "jrot", "jvel", "javel", "prior", "motion"):
        np.testing.assert_allclose(best[k], 1.0)
    np.testing.assert_allclose(best["total"], cfg.w_traj + cfg.w_motion + cfg.w_prior)
    worse = reward_terms(sim, _state(rng), sim, mask, sim.pos[:, 0, :2] + 0.1, z, z + 0.5, np.ones(3), cfg)
    assert np.all(worse["total"] < best["total"])
    empty = reward_terms(sim, _state(rng), sim, np.zeros((3, 24), bool), sim.pos[:, 0, :2], z, z, np.zeros(3), cfg)
    np.testing.assert_allclose(empty["motion"], 1.0)  # nothing to track


def _standing(n=1):
    pos = np.zeros((n, 24, 3))
    pos[..., 2] = 1.0
    q = rot.quat_identity((n, 24))
    return BodyState(pos, q, np.zeros((n, 24, 3)), np.zeros((n, 24, 3)))


@pytest.mark.parametrize("case", ["trajectory", "tracking", "fall", "pelvis_low", "timeout", "none"])
def test_each_termination_triggers(case):
    sim, ref = _standing(), _standing()
    mask = np.zeros((1, 24), dtype=bool)
    traj = np.zeros((1, 2))
    ground = np.zeros((1, 24))
    steps = np.array([10])
    cfg = TerminationConfig()
    expected = {"none": Termination.NONE}
    if case == "trajectory":
        traj = traj + 0.6
        expected[case] = Termination.TRAJECTORY
    elif case == "tracking":
        mask[0, cv.BODY_INDEX["L_Hand"]] = True
        ref.pos[0, cv.BODY_INDEX["L_Hand"], 0] += 0.35
        expected[case] = Termination.TRACKING
    elif case == "fall":
        sim.pos[0, cv.BODY_INDEX["Head"], 2] = 0.05
        expected[case] = Termination.FALL
    elif case == "pelvis_low":
        sim.pos[0, 0, 2] = 0.4
        expected[case] = Termination.FALL
    elif case == "timeout":
        steps = np.array([cfg.episode_steps])
        expected[case] = Termination.TIMEOUT
    assert terminations(sim, ref, mask, traj, ground, steps, cfg)[0] == expected[case]


def test_height_map_matches_an_analytic_plane():
    terrain = _plane()
    rng = np.random.default_rng(3)
    sim = _state(rng, n=2)
    obs = compute_observations(sim, sim, np.zeros((2, 24), bool), np.zeros((2, 10, 2)), terrain)
    hm = obs[:, observation_layout(False)["height_map"].slice]
    yaw = rot.heading_angle(sim.rot[:, 0])
    pts = height_map_points()
    for i in range(2):
        c, s = np.cos(yaw[i]), np.sin(yaw[i])
        wx = c * pts[:, 0] - s * pts[:, 1]
        wy = s * pts[:, 0] + c * pts[:, 1]
        np.testing.assert_allclose(hm[i], 0.05 * wx - 0.03 * wy, atol=1e-5)  # relative to the root's ground


@pytest.fixture(scope="module")
def small_pool():
    terrain = make_terrain("curb", seed=2)
    return terrain, build_pool(terrain, n_plans=2, duration=14.0, seed=0)


def test_env_steps_and_is_deterministic(small_pool):
    terrain, pool = small_pool
    cfg = EnvConfig(num_envs=4, seed=7)
    runs = []
    for _ in range(2):
        env = PedestrianEnv(cfg, pool=pool, terrain=terrain)
        obs = [env.reset()]
        rng = np.random.default_rng(0)
        for _ in range(100):
            r = env.step(rng.uniform(-0.3, 0.3, size=(4, 69)))
            obs.append(r.obs)
            assert set(r.rewards) >= {"traj", "jpos", "jrot", "jvel", "javel", "prior", "energy", "smooth", "total"}
        runs.append(np.stack(obs))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert runs[0].shape == (101, 4, 1594) and np.isfinite(runs[0]).all()


def test_reference_state_initialisation_matches_the_reference(small_pool):
    terrain, pool = small_pool
    env = PedestrianEnv(EnvConfig(num_envs=3, seed=1), pool=pool, terrain=terrain)
    env.reset()
    sim = env._sim_state()
    ref = pool.state(env.frame)
    np.testing.assert_allclose(sim.pos[:, 0], ref.pos[:, 0], atol=1e-6)
    assert np.abs(sim.pos - ref.pos).max() < 0.05  # hinge limits may clip a little
    r = env.step(np.zeros((3, 69)))  # tracking the reference with zero residual: small errors
    after = env.frame
    np.testing.assert_allclose(env._sim_state().pos[:, 0], pool.body.pos[after, 0], atol=0.03)
    # the trajectory reward is the reference's own (its root may cut a corner of the path)
    ref_traj = np.exp(-2.0 * np.linalg.norm(pool.body.pos[after, 0, :2] - pool.traj_now[after], axis=-1))
    np.testing.assert_allclose(r.rewards["traj"], ref_traj, atol=0.05)


def test_pushes_move_the_pelvis_for_their_duration_and_end(small_pool):
    terrain, pool = small_pool
    frames = pool.starts[:2] + 30
    base = PedestrianEnv(EnvConfig(num_envs=2, seed=3), pool=pool, terrain=terrain)
    pushed = PedestrianEnv(EnvConfig(num_envs=2, seed=3, push_rate=1e6, push_force=(300.0, 300.0), push_seconds=0.2),
                           pool=pool, terrain=terrain)  # fmt: skip
    for env in (base, pushed):
        env.reset(frames=frames)
    z = np.zeros((2, 69))
    for _ in range(3):
        base.step(z)
        pushed.step(z)
    np.testing.assert_allclose(np.linalg.norm(pushed.push, axis=1), 300.0)
    np.testing.assert_allclose(pushed.push[:, 2], 0.0)  # horizontal
    np.testing.assert_allclose(pushed._xfrc[:, 1, :3], pushed.push)
    direction = pushed.push[:, :2] / 300.0
    moved = np.sum((pushed._sim_state().pos[:, 0, :2] - base._sim_state().pos[:, 0, :2]) * direction, axis=1)
    assert np.all(moved > 0.01)  # pushed the way the force points
    state = pushed.get_state()
    np.testing.assert_array_equal(state["envpush"], pushed.push)
    pushed.config = dataclasses.replace(pushed.config, push_rate=1e-12)  # no new pushes from here
    for _ in range(4):  # a push acts for 6 steps (0.2 s); this one has acted for 3
        assert pushed.push.any()
        pushed.step(z)
    assert not pushed.push.any() and not pushed._xfrc.any()


def test_non_finite_actions_are_rejected(small_pool):
    terrain, pool = small_pool
    env = PedestrianEnv(EnvConfig(num_envs=2), pool=pool, terrain=terrain)
    env.reset()
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full((2, 69), np.nan))


def test_amp_hook_feeds_the_reward(small_pool):
    terrain, pool = small_pool
    cfg = EnvConfig(num_envs=2, reward=RewardConfig(w_amp=0.5))
    env = PedestrianEnv(cfg, pool=pool, terrain=terrain)
    env.reset()
    env.amp_reward_fn = lambda prev, cur: np.full(len(cur.pos), 2.0)
    r = env.step(np.zeros((2, 69)))
    np.testing.assert_allclose(r.rewards["amp"], 2.0)


def test_goal_lookahead_observes_the_frame_the_step_aims_for(small_pool):
    terrain, pool = small_pool
    layout = observation_layout(True)
    obs = {}
    for k in (0, 1):
        env = PedestrianEnv(EnvConfig(num_envs=2, seed=3, goal_lookahead=k), pool=pool, terrain=terrain)
        frames = np.array([10, 40])
        obs[k] = env.reset(frames=frames)
        sim = env._sim_state()
        goal = pool.state(frames + k)
        yaw = rot.heading_angle(sim.rot[:, 0])
        c, s = np.cos(yaw), np.sin(yaw)
        d = goal.pos[:, 0] - sim.pos[:, 0]  # the pelvis goal in the heading frame (masked or not)
        got = obs[k][:, layout["prior_dpos"].slice].reshape(2, 24, 3)[:, 0]
        np.testing.assert_allclose(got[:, 0], c * d[:, 0] + s * d[:, 1], atol=1e-5)
        np.testing.assert_allclose(got[:, 1], -s * d[:, 0] + c * d[:, 1], atol=1e-5)
    assert np.abs(obs[0] - obs[1]).max() > 1e-3  # the goal moved on by a frame


def test_reference_preview_shows_the_reference_ahead_within_its_plan(small_pool):
    """``ref_preview``: the reference pelvis and ankles k frames ahead, held at the plan's last frame."""
    terrain, pool = small_pool
    offsets = (5, 20)
    env = PedestrianEnv(EnvConfig(num_envs=2, seed=3, ref_preview=offsets), pool=pool, terrain=terrain)
    last = int(pool.starts[1]) - 1
    frames = np.array([10, last - 8])  # the second one's 20-frame preview runs past its plan's end
    obs = env.reset(frames=frames)
    block = observation_layout(True, len(offsets))["preview"]
    assert obs.shape[1] == block.start + block.size == observation_size(True) + 22
    got = obs[:, block.slice].reshape(2, 2, 11)
    sim = env._sim_state()
    yaw = rot.heading_angle(sim.rot[:, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    for i, k in enumerate(offsets):
        ahead = np.minimum(frames + k, last)
        assert ahead[1] == (last if k == 20 else frames[1] + k)
        for j, body in ((0, 0), (5, cv.BODY_INDEX["L_Ankle"]), (8, cv.BODY_INDEX["R_Ankle"])):
            d = pool.body.pos[ahead, body] - sim.pos[:, 0]
            np.testing.assert_allclose(got[:, i, j], c * d[:, 0] + s * d[:, 1], atol=1e-5)
            np.testing.assert_allclose(got[:, i, j + 1], -s * d[:, 0] + c * d[:, 1], atol=1e-5)
            np.testing.assert_allclose(got[:, i, j + 2], d[:, 2], atol=1e-5)
        dyaw = rot.heading_angle(pool.body.rot[ahead, 0]) - yaw
        np.testing.assert_allclose(got[:, i, 3:5], np.stack([np.cos(dyaw), np.sin(dyaw)], -1), atol=1e-5)
    # the reference walks on: the pelvis 20 frames ahead is further forward than 5 frames ahead
    assert got[0, 1, 0] > got[0, 0, 0] + 0.2
    # everything before the block is the observation without a preview
    plain = PedestrianEnv(EnvConfig(num_envs=2, seed=3), pool=pool, terrain=terrain).reset(frames=frames)
    np.testing.assert_array_equal(obs[:, : block.start], plain)


def test_pool_paths_stay_on_the_terrain():
    """Beyond the height field there is no ground: every planned frame of the pool is on it."""
    from pacer_plus_core.trajectory import SamplerConfig, sample_trajectory_on

    terrain = make_terrain("flat")  # 20 m: unbounded 20 s paths left it for 44 % of their frames
    pool = build_pool(terrain, n_plans=6, duration=20.0, seed=0)
    assert terrain.contains(pool.body.pos[:, 0, :2], margin=0.5).all()
    assert not terrain.contains(np.array([[terrain.origin[0] - 0.1, 0.0]])).any()
    straight = SamplerConfig(duration=20.0, speed_range=(1.4, 1.4), heading_noise=0.0, sharp_turn_rate=0.0,
                             speed_change_rate=0.0, stop_rate=0.0)  # fmt: skip
    with pytest.raises(ValueError, match="larger terrain"):  # 28 m straight: cannot fit in 20 m
        sample_trajectory_on(np.random.default_rng(0), terrain, straight)
    big = make_terrain("flat", size=40.0)
    traj = sample_trajectory_on(np.random.default_rng(0), big, straight)
    assert big.contains(traj.points, margin=1.0).all()


def test_repathed_plans_switch_paths_continuously_and_end_standing():
    """A re-pathed plan: a second segment from where the first stops, blended in (no pose jump),
    no look-ahead across the switch, standing at the end; every frame on the terrain."""
    terrain = make_terrain("flat")
    pool = build_pool(terrain, n_plans=4, duration=10.0, seed=2, content_prob=0.0, repath_prob=1.0)
    assert pool.segments is not None and len(pool.segments) == 2 * pool.num_plans + 1
    assert set(pool.starts) <= set(pool.segments)
    assert terrain.contains(pool.body.pos[:, 0, :2], margin=0.5).all()
    switches = [s for s in pool.segments[1:-1] if s not in pool.starts]
    assert len(switches) == pool.num_plans
    steps = np.linalg.norm(np.diff(pool.body.pos, axis=0), axis=-1).max(axis=1)  # fastest body, per frame
    steps[np.r_[pool.segments[1:-1]] - 1] = 0.0
    for s in switches:
        step = np.linalg.norm(pool.body.pos[s] - pool.body.pos[s - 1], axis=-1).max()
        assert step < 1.2 * steps.max()  # no faster than a walking frame (unblended: 0.5-1.0 m)
        assert pool.ahead(np.array([s - 3]), 10)[0] == s - 1  # held at the first path's last frame
    ends = pool.starts[1:] - 1
    assert np.linalg.norm(pool.root_vel[ends, :2], axis=1).max() < 0.15  # the second path ends standing
    plain = build_pool(terrain, n_plans=4, duration=10.0, seed=2, content_prob=0.0)
    assert plain.segments is None


def test_previous_poses_invert_the_finite_difference_velocities():
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(3, 24, 3))
    quat = rot.quat_from_axis_angle(rng.normal(size=(3, 24, 3)))
    vel, angvel = rng.normal(size=(3, 24, 3)), rng.normal(size=(3, 24, 3))
    prev_pos, prev_rot = previous_poses(pos, quat, vel, angvel)
    np.testing.assert_allclose((pos - prev_pos) / cv.CONTROL_DT, vel, atol=1e-9)
    np.testing.assert_allclose(rot.angular_velocity(prev_rot, quat, cv.CONTROL_DT), angvel, atol=1e-6)


def test_pool_planner_settings_reach_the_pool_plans():
    """``EnvConfig.pool_planner`` is what the pool's plans are planned with (here: a yaw-rate cap)."""
    from pacer_plus_core.planner import PlannerConfig
    from pacer_plus_core.trajectory import SamplerConfig

    terrain = make_terrain("flat")
    turns = SamplerConfig(duration=8.0, sharp_turn_rate=1.0)

    def largest_yaw_rate(pool):
        yaw = np.unwrap(rot.heading_angle(pool.body.rot[:, 0]))
        rate = np.abs(np.convolve(np.diff(yaw), np.ones(9) / 9, mode="valid")) * cv.CONTROL_HZ
        rate[np.isin(np.arange(len(rate)), pool.starts[:, None] - np.arange(10))] = 0.0  # not across plans
        return rate.max()

    free = build_pool(terrain, n_plans=3, duration=8.0, seed=1, sampler=turns)
    capped = build_pool(terrain, n_plans=3, duration=8.0, seed=1, sampler=turns,
                        planner=PlannerConfig(max_yaw_rate=1.0))  # fmt: skip
    assert largest_yaw_rate(free) > 2.0
    assert largest_yaw_rate(capped) < 1.3  # the pelvis sways a little about the capped heading
    cfg = EnvConfig(num_envs=1, terrain="flat", pool_plans=3, pool_seconds=8.0, seed=1, sampler=turns,
                    pool_planner=PlannerConfig(max_yaw_rate=1.0))  # fmt: skip
    assert largest_yaw_rate(PedestrianEnv(cfg).pool) < 1.3


@pytest.mark.parametrize("speed", [0.6, 1.4])
def test_the_pd_alone_holds_a_planned_stop_from_rest(speed):
    """The stance a planned walk stops in is statically stable on this plant: reset at rest at a
    standing frame, zero residual actions keep the body up for 3 s. Before 2026-12-18 the planner
    left the pelvis 10-12 cm further forward over the feet than the idle clip, and the body fell
    within 1.5 s."""
    from pacer_plus_core.env.references import pool_from_plans
    from pacer_plus_core.env.sampling import MaskSampler
    from pacer_plus_core.planner import plan
    from pacer_plus_core.trajectory import Trajectory

    flat = make_terrain("flat", seed=0)
    traj = Trajectory.from_waypoints([[-4, 0], [0, 0]], speed=speed)
    result = plan(traj, duration=4.0 / speed + 6.0, height_fn=flat)
    steps = 90
    cfg = EnvConfig(num_envs=1, masks=MaskSampler(probs=(("whole", 1.0),), switch_range=(1e6, 1e6 + 1)))
    cfg = dataclasses.replace(cfg, termination=dataclasses.replace(cfg.termination, episode_steps=steps + 2,
                                                                   max_joint_error=float("inf"),
                                                                   max_traj_error=float("inf")))  # fmt: skip
    env = PedestrianEnv(cfg, pool=pool_from_plans([result]), terrain=flat)
    env.reset(frames=np.array([result.reference.num_frames - steps - 2]))
    for _ in range(steps):
        r = env.step(np.zeros((1, 69)))
        assert r.reason[0] == 0, Termination(int(r.reason[0])).name


def test_the_assist_boost_rises_only_for_a_body_about_to_fall():
    """``control.boosted_scale``: upright and at the reference height, the scale holds; tipped past
    ``assist_boost_tilt`` or sunk past ``assist_boost_sink`` it rises to ``assist_boost`` over the ramps;
    a body at scale 0 (released, unassisted) gets nothing; with ``assist_boost`` 0 the wrench is the plain one."""
    from pacer_plus_core.env import control

    cfg = EnvConfig(assist=0.4, assist_boost=1.0)
    tilt = lambda deg: rot.quat_from_axis_angle(np.array([[1.0, 0.0, 0.0]]) * np.radians(deg))[0]  # noqa: E731
    quat = np.stack([tilt(0), tilt(10), tilt(60), tilt(0), tilt(0), tilt(60)])
    pos = np.array([[0, 0, 0.9]] * 6, dtype=float)
    pos[3, 2], pos[4, 2] = 0.85, 0.6  # 5 cm (within assist_boost_sink) and 30 cm below the reference
    ref = np.array([[0, 0, 0.9]] * 6, dtype=float)
    scale = np.array([0.4, 0.4, 0.4, 0.4, 0.4, 0.0])[:, None]
    s = control.boosted_scale(scale, cfg, pos, ref, quat)[:, 0]
    np.testing.assert_allclose(s, [0.4, 0.4, 1.0, 0.4, 1.0, 0.0])
    half = 1.0 - (cfg.assist_boost_tilt - control.BOOST_RAMP_UP / 2)  # up-axis z halfway up the ramp
    q = rot.quat_from_axis_angle(np.array([[np.arccos(1.0 - half), 0.0, 0.0]]))
    np.testing.assert_allclose(control.boosted_scale(0.4, cfg, pos[:1], ref[:1], q), [[0.7]], atol=1e-9)
    ahead = ref + np.array([0.3, 0.0, 0.0])
    args = (pos, np.zeros((6, 3)), quat, np.zeros((6, 3)), ahead, np.zeros((6, 3)), np.tile(tilt(0), (6, 1)),
            np.zeros((6, 3)))  # fmt: skip
    f_plain, _ = control.assist_wrench(scale, EnvConfig(assist=0.4), *args)
    f_boost, _ = control.assist_wrench(scale, cfg, *args)
    n_plain, n_boost = np.linalg.norm(f_plain, axis=1), np.linalg.norm(f_boost, axis=1)
    np.testing.assert_allclose(n_boost[[0, 1, 3, 5]], n_plain[[0, 1, 3, 5]])
    assert n_boost[2] > 2 * n_plain[2] and n_boost[4] > 2 * n_plain[4] and n_plain[5] == 0.0


@pytest.mark.parametrize("frame", [-3, 0, 1, 200, 395, 398, 500])
def test_blend_pool_gives_what_a_blended_pool_from_plans_gives(frame):
    """A runtime re-path blends a pool made off the loop: the same arrays as the whole blended computation."""
    from pacer_plus_core.env.references import blend_pool, pool_from_plans
    from pacer_plus_core.planner import plan
    from pacer_plus_core.trajectory import Trajectory

    result = plan(Trajectory.from_waypoints(np.array([[0.0, 0.0], [15.0, 2.0]]), speed=1.3), content=None)
    base = pool_from_plans([result])
    k = int(np.clip(frame, 0, result.reference.num_frames - 1))
    turn = rot.quat_from_heading(np.full(cv.NUM_BODIES, 0.3))
    shown = (base.body.pos[k] + 0.05, rot.quat_mul(turn, base.body.rot[k]), base.hinge[k] + 0.1)
    whole = pool_from_plans([result], blend=(shown, frame))
    fast = blend_pool(pool_from_plans([result]), result, shown, frame)
    for name in ("pos", "rot", "vel", "angvel"):
        np.testing.assert_allclose(getattr(fast.body, name), getattr(whole.body, name), atol=1e-12, err_msg=name)
    for name in ("hinge", "hinge_vel", "root_vel", "root_angvel_local", "traj_now", "traj_future"):
        np.testing.assert_allclose(getattr(fast, name), getattr(whole, name), atol=1e-12, err_msg=name)
    assert not np.allclose(whole.body.pos, base.body.pos)  # the blend did something
