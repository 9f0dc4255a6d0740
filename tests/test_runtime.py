"""The runtime: modes, add/update/remove, falls and recovery, seamless switching, determinism, scenarios."""

import logging
import math

import numpy as np
import pytest
import torch

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.layout import observation_size
from pacer_plus_core.env.references import pool_from_plans
from pacer_plus_core.policy import Policy, save_policy
from pacer_plus_core.policy.networks import ActorCritic
from pacer_plus_core.runtime import Mode, Simulation
from pacer_plus_core.runtime.scenario import ScenarioError, load_scenario, parse_scenario
from pacer_plus_core.training.config import load_config, to_dict
from pacer_plus_core.trajectory import Trajectory


@pytest.fixture(scope="module")
def untrained(tmp_path_factory):
    """A policy file of any quality (an untrained network) with the ``cpu`` control."""
    torch.manual_seed(0)
    cfg = load_config("cpu", ["ppo.actor_hidden=64,64", "ppo.critic_hidden=64,64", "env.assist=0"])
    model = ActorCritic(observation_size(True), 69, (64, 64), (64, 64), cfg.ppo.init_log_std)
    path = save_policy(model.state_dict(), to_dict(cfg), 0, tmp_path_factory.mktemp("p") / "p.safetensors")
    return Policy(path)


def _walk(y=0.0, speed=1.2):
    return Trajectory.from_waypoints(np.array([[0.0, y], [8.0, y]]), speed=speed)


def test_kinematic_add_update_remove_and_start_times():
    sim = Simulation("flat")
    sim.add("a", _walk(), mode="kinematic")
    sim.add("b", _walk(2.0), mode="kinematic", start_time=1.0)
    assert [s.pid for s in sim.states()] == ["a"]
    for _ in range(45):
        sim.step()
    states = {s.pid: s for s in sim.states()}
    assert set(states) == {"a", "b"}
    assert states["a"].pos[0, 0] > 1.0 > states["b"].pos[0, 0]  # b started a second later
    assert states["a"].traj_error < 0.15 and states["a"].tracking_error == 0.0
    before = states["a"].pos.copy()
    sim.update("a", trajectory=Trajectory.from_waypoints(np.array([before[0, :2], before[0, :2] + [0, 5]])))
    sim.step()
    after = {s.pid: s for s in sim.states()}["a"].pos
    assert np.abs(after - before).max() < 0.1  # re-planned onto a new path without a pop
    sim.remove("b")
    sim.remove("unknown")
    assert [s.pid for s in sim.states()] == ["a"]
    with pytest.raises(KeyError, match="no pedestrian"):
        sim.update("zz", mode="physics")
    with pytest.raises(ValueError, match="id"):
        sim.add("bad id", _walk())


def test_no_policy_runs_kinematic_loudly(caplog):
    with caplog.at_level(logging.WARNING):
        sim = Simulation("flat")
    assert "KINEMATIC" in caplog.text
    sim.add("p", _walk())
    sim.step()
    s = sim.states()[0]
    assert s.mode is Mode.KINEMATIC and any("KINEMATIC" in w for w in s.warnings)


def test_physics_falls_are_detected_and_recovered(untrained):
    sim = Simulation("flat", policy=untrained, recover_after=0.5)
    sim.add("p", _walk())
    seen_fallen = seen_recovering = False
    for _ in range(150):
        sim.step()
        s = sim.states()[0]
        assert s.mode is Mode.PHYSICS and np.all(np.isfinite(s.pos))
        seen_fallen |= s.fallen
        seen_recovering |= s.recovering
    assert seen_fallen and seen_recovering and s.falls >= 1  # an untrained policy falls, and is brought back
    assert s.traj_error < 1.5  # re-initialised on its path, so it never drifts away


def _joint_trajectory(policy, seed):
    sim = Simulation("curb", policy=policy, seed=seed)
    for i in range(3):
        sim.add(str(i), _walk(1.0 + i), content="wave_right" if i == 1 else None)
    out = []
    for _ in range(40):
        sim.step()
        out.append(np.stack([s.hinge for s in sim.states()]))
    sim.close()
    return np.stack(out)


def test_same_seed_same_joint_trajectories(untrained):
    a, b = _joint_trajectory(untrained, 0), _joint_trajectory(untrained, 0)
    assert np.array_equal(a, b)


def test_a_policy_file_replaced_while_running_changes_nothing(untrained, tmp_path):
    """The runtime (and the node, which holds the same ``Policy``) keeps the weights it loaded: the
    file overwritten with garbage, then deleted, mid-run gives the same joint trajectories."""
    import shutil

    path = tmp_path / "live.safetensors"
    shutil.copy(untrained.path, path)
    want = _joint_trajectory(untrained, 0)
    sim = Simulation("curb", policy=Policy(path), seed=0)
    for i in range(3):
        sim.add(str(i), _walk(1.0 + i), content="wave_right" if i == 1 else None)
    got = []
    for k in range(40):
        if k == 10:
            path.write_bytes(b"\x00garbage" * 100)
        if k == 25:
            path.unlink()
        sim.step()
        got.append(np.stack([s.hinge for s in sim.states()]))
    sim.close()
    assert np.array_equal(np.stack(got), want)


def _jumps(positions):
    """Per frame, the largest body displacement beyond what the neighbouring frames predict (m)."""
    p = np.stack(positions)
    return np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max(axis=1)


def test_mode_switches_are_seamless(untrained):
    sim = Simulation("flat", policy=untrained)
    sim.add("p", _walk(), mode="kinematic")
    pos = []
    for k in range(40):
        if k == 15:
            sim.update("p", mode="physics")
        if k == 22:
            sim.update("p", mode="kinematic")
        sim.step()
        s = sim.states()[0]
        pos.append(s.pos.copy())
        assert s.mode is (Mode.PHYSICS if 15 <= k < 22 else Mode.KINEMATIC)
    kinematic_only = []
    ref = Simulation("flat")
    ref.add("p", _walk(), mode="kinematic")
    for _ in range(40):
        ref.step()
        kinematic_only.append(ref.states()[0].pos.copy())
    # a pop is a jump of tens of centimetres in one frame; around the switches the motion stays within a
    # few centimetres of the reference's own frame-to-frame acceleration
    extra = _jumps(pos) - _jumps(kinematic_only)
    assert extra[12:30].max() < 0.04, extra.round(3)


def test_bad_content_at_run_time_is_dropped_with_a_warning(caplog):
    sim = Simulation("flat")
    with caplog.at_level(logging.WARNING):
        sim.add("good", _walk(), content="wave_right", mode="kinematic")
        sim.add("bad", _walk(2.0), content="/nonexistent/motion.bvh", mode="kinematic")
    assert "dropped" in caplog.text
    for _ in range(60):
        sim.step()
    states = {s.pid: s for s in sim.states()}
    assert states["bad"].warnings and not states["good"].warnings
    assert states["bad"].traj_error < 0.2 and states["good"].traj_error < 0.2


def test_shipped_scenarios_validate():
    for name in ("crossing", "sidewalk_crowd", "wave_at_car"):
        sc = load_scenario(name)
        assert sc.pedestrians and sc.duration > 0


def test_scenario_errors_are_all_named(tmp_path):
    doc = {
        "duration": 5, "terrain": "curb", "colour": "red",
        "pedestrians": [
            {"id": "a", "path": [[0, 0], [float("nan"), 1]]},
            {"id": "b", "path": [[0, 0], [5, 0]], "content": "xqzv flurble wibble"},
            {"id": "c", "path": [[0, 0], [5, 0]], "content": "missing.bvh"},
            {"id": "d", "path": [[0, 0], [5, 0]], "parts": ["R_Elbow", "Tail"], "speeed": 1.0},
        ],
    }  # fmt: skip
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, str(tmp_path / "bad.yaml"), tmp_path)
    text = str(err.value)
    lines = text.splitlines()
    assert all(line.startswith(str(tmp_path / "bad.yaml")) for line in lines)
    assert any("colour" in line and "unknown field" in line for line in lines)
    assert any("pedestrians[0].path[1][0]" in line and "finite" in line for line in lines)
    assert any("pedestrians[1].content" in line and "no motion matches" in line for line in lines)
    assert any("pedestrians[2].content" in line and "does not exist" in line for line in lines)
    assert any("pedestrians[3].parts" in line and "Tail" in line for line in lines)
    assert any("pedestrians[3].speeed" in line for line in lines)


def test_run_refuses_a_bad_scenario_before_simulating(tmp_path, capsys):
    from pacer_plus_core.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: 5\npedestrians:\n  - {id: a, path: [[0, 0]], mode: flying}\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "out"), "--policy", "none", "--no-progress"]) == 2
    assert "pedestrians[0].mode" in capsys.readouterr().err
    assert not (tmp_path / "out" / "bag").exists()
    assert math.isfinite(cv.CONTROL_HZ)


def test_runtime_observes_what_the_training_environment_observes(tmp_path):
    """The product runs the policy on the observations it was trained on (a stale pose once differed)."""
    from pacer_plus_core.env.pedestrian_env import EnvConfig, PedestrianEnv
    from pacer_plus_core.env.sampling import MaskSampler

    torch.manual_seed(1)
    cfg = load_config("cpu", ["ppo.actor_hidden=64,64", "ppo.critic_hidden=64,64", "env.assist=0",
                              "env.goal_lookahead=1"])  # fmt: skip
    model = ActorCritic(observation_size(True), 69, (64, 64), (64, 64), cfg.ppo.init_log_std)
    policy = Policy(save_policy(model.state_dict(), to_dict(cfg), 0, tmp_path / "p.safetensors"))
    seen = []

    class Recording:
        def __getattr__(self, name):
            return getattr(policy, name)

        def __call__(self, obs):
            seen.append(obs.copy())
            return policy(obs)

    sim = Simulation("flat", policy=policy)
    sim.policy = Recording()
    sim.add("p", _walk())
    for _ in range(6):
        sim.step()
    p = sim.pedestrians["p"]
    env_cfg = EnvConfig(num_envs=1, masks=MaskSampler(probs=(("none", 1.0),), switch_range=(1e6, 1e6 + 1)),
                        **policy.env_overrides())  # fmt: skip
    env = PedestrianEnv(env_cfg, pool=p.pool, terrain=sim.terrain)
    obs = env.reset(frames=np.array([0]))
    for k in range(6):
        np.testing.assert_allclose(obs, seen[k], atol=1e-4, err_msg=f"step {k}")
        obs = env.step(policy(obs)).obs
    np.testing.assert_allclose(env.body_poses()[0][0], sim.states()[0].pos, atol=1e-6)


def test_a_policy_is_assisted_with_the_gains_it_trained_with(tmp_path):
    """A file trained with an orientation-only assist (``assist_kp = kd = 0``) is run with it: no pelvis force."""
    from pacer_plus_core.runtime.session import resolve_policy

    cfg = load_config("cpu", ["ppo.actor_hidden=64,64", "ppo.critic_hidden=64,64", "env.assist=0.4",
                              "env.assist_kp=0", "env.assist_kd=0"])  # fmt: skip
    model = ActorCritic(observation_size(True), 69, (64, 64), (64, 64), cfg.ppo.init_log_std)
    policy = Policy(save_policy(model.state_dict(), to_dict(cfg), 0, tmp_path / "p.safetensors"))
    assert policy.env_overrides()["assist_kp"] == 0.0 and policy.env_overrides()["assist_kp_rot"] == 600.0
    sim = Simulation("flat", policy=resolve_policy(str(policy.path), assist=0.5))
    assert sim.env_cfg.assist_kp == 0.0 and sim.env_cfg.assist_kd == 0.0
    sim.add("p", _walk())
    for _ in range(10):
        sim.step()
        assert sim.states()[0].assist_force == 0.0  # the orientation PD only: torque, no force


def test_assist_override_reaches_the_pelvis(untrained):
    """``resolve_policy(..., assist=X)`` (``--assist``, the node's ``assist``): the pelvis wrench is applied."""
    from pacer_plus_core.runtime.session import resolve_policy

    assert resolve_policy(str(untrained.path)).assist == 0.0  # the file's own
    helped = resolve_policy(str(untrained.path), assist=0.5)
    assert helped.assist == 0.5
    sim = Simulation("flat", policy=helped)
    sim.add("p", _walk())
    forces = []
    for _ in range(10):
        sim.step()
        forces.append(sim.states()[0].assist_force)
    assert max(forces) > 0.0
    assert resolve_policy("none", assist=0.5) is None
    with pytest.raises(ValueError, match="assist"):
        resolve_policy(str(untrained.path), assist=1.5)


def test_the_runtime_simulates_a_policy_with_the_physics_it_was_trained_with(tmp_path):
    """A file records its physics (``env.physics``); the runtime builds and steps its bodies with it."""
    torch.manual_seed(0)
    cfg = load_config("cpu", ["ppo.actor_hidden=64,64", "ppo.critic_hidden=64,64", "env.assist=0",
                              "env.physics.substeps=4", "env.physics.contact_timeconst=0.02"])  # fmt: skip
    model = ActorCritic(observation_size(True), 69, (64, 64), (64, 64), cfg.ppo.init_log_std)
    policy = Policy(save_policy(model.state_dict(), to_dict(cfg), 0, tmp_path / "p120.safetensors"))
    assert policy.physics_hz == 120.0
    sim = Simulation("flat", policy=policy)
    sim.add("a", _walk())
    steps = []
    sim.worlds.step = (lambda run: lambda peds: (steps.append(peds[0].data.time), run(peds)))(sim.worlds.step)
    for _ in range(3):
        sim.step()
    m = sim.model_of("a")
    assert m.opt.timestep == pytest.approx(1 / 120) and m.geom_solref[0, 0] == pytest.approx(0.02)
    assert len(steps) == 3 and np.diff(steps) == pytest.approx(cv.CONTROL_DT)  # 4 steps of 1/120 s each


def test_the_runtime_observes_the_reference_preview_a_policy_was_trained_with(tmp_path):
    """A file with ``env.ref_preview``: the runtime's observation carries the reference ahead."""
    torch.manual_seed(0)
    offsets = (5, 15, 30)
    cfg = load_config("cpu", ["ppo.actor_hidden=64,64", "ppo.critic_hidden=64,64", "env.assist=0",
                              "env.ref_preview=5,15,30"])  # fmt: skip
    model = ActorCritic(observation_size(True, 3), 69, (64, 64), (64, 64), cfg.ppo.init_log_std)
    policy = Policy(save_policy(model.state_dict(), to_dict(cfg), 0, tmp_path / "pv.safetensors"))
    assert policy.ref_preview == offsets
    seen = []
    act = policy.actor
    policy.actor = lambda obs: (seen.append(np.array(obs, copy=True)), act(obs))[1]
    sim = Simulation("flat", policy=policy)
    sim.add("a", _walk(speed=1.2))
    for _ in range(2):
        sim.step()
    assert seen and seen[0].shape == (1, observation_size(True, 3))
    rows = seen[0][0, -33:].reshape(3, 11)
    for row, k in zip(rows, offsets, strict=True):  # the pelvis ahead on the straight +x path
        assert row[0] == pytest.approx(1.2 * k / cv.CONTROL_HZ, abs=0.12), k
        assert abs(row[1]) < 0.1 and row[3] > 0.95
    assert rows[2, 0] > rows[1, 0] > rows[0, 0]


def test_a_path_that_leaves_the_terrain_is_warned_about(caplog):
    sim = Simulation("flat")
    with caplog.at_level(logging.WARNING):
        sim.add("in", _walk())
    assert "leaves" not in caplog.text
    with caplog.at_level(logging.WARNING):
        sim.add("out", Trajectory.from_waypoints(np.array([[0.0, 0.0], [30.0, 0.0]]), speed=1.2), mode="kinematic")
    assert "pedestrian out: path leaves the 20 x 20 m terrain at (10." in caplog.text
    sim.step()  # and the simulation goes on
    assert {s.pid for s in sim.states()} == {"in", "out"}


def _car_and_walker(policy, car: bool, frames: int = 150):
    """A pedestrian walking +x at 1.2 m/s; with ``car`` a car box drives -y at 5 m/s across its path."""
    sim = Simulation("flat", policy=policy, vehicle_slots=1, threads=1)
    sim.add("p", Trajectory.from_waypoints(np.array([[0.0, 0.0], [9.0, 0.0]]), speed=1.2))
    out = []
    for _ in range(frames):
        y = 8.0 - 5.0 * max(0.0, sim.time - 1.9)  # reaches the path after ~3 s
        sim.set_vehicles(np.array([[4.2, y, -math.pi / 2]]) if car else np.zeros((0, 3)))
        sim.step()
        out.append(sim.states()[0])
    return sim, out


def test_a_car_releases_the_assist_at_first_contact_and_the_body_takes_the_hit():
    """The shipped policy with its file's assist: walking alone it stays up; a car driven into it
    releases the assist in the frame of first contact, displaces the body and is flagged."""
    from pacer_plus_core.runtime.session import DEFAULT_POLICY

    policy = Policy(DEFAULT_POLICY)
    assert policy.assist > 0.0  # the shipped physics mode is assisted, and says so
    _, alone = _car_and_walker(policy, car=False)
    assert not any(s.fallen for s in alone) and alone[-1].falls == 0
    assert not any(s.assist_released for s in alone) and alone[-1].assist_force > 0.0
    sim, hit = _car_and_walker(policy, car=True)
    first = next(k for k, s in enumerate(hit) if s.vehicle_contact)
    assert hit[first].assist_released and hit[first + 1].assist_force == 0.0  # let go at once
    assert not any(s.assist_released for s in hit[:first])
    assert sim.vehicle_contacts >= 1 and sim.assist_releases >= 1
    pairs = zip(hit[first : first + 30], alone[first : first + 30], strict=True)
    shift = max(abs(h.pos[0, 1] - a.pos[0, 1]) for h, a in pairs)
    assert shift > 0.15  # the body is displaced sideways by the car
    assert any(s.fallen for s in hit[first:]) or any(s.assist_released for s in hit[first + 5 : first + 20])


def test_an_impulse_above_the_threshold_releases_the_assist(untrained):
    from pacer_plus_core.runtime.session import resolve_policy

    sim = Simulation("flat", policy=resolve_policy(str(untrained.path), assist=0.8), assist_rearm_s=0.5)
    sim.add("p", _walk())
    for _ in range(5):
        sim.step()
    sim.push("p", [5.0, 0.0, 0.0])  # below the threshold: held
    sim.step()
    assert not sim.states()[0].assist_released
    sim.push("p", [0.0, 40.0, 0.0])
    sim.step()
    s = sim.states()[0]
    assert s.assist_released and s.assist_force == 0.0 and sim.assist_releases == 1
    with pytest.raises(ValueError, match="impulse"):
        sim.push("p", [float("nan"), 0.0, 0.0])
    figures = sim.assist_figures()
    assert figures["assist"] == 0.8 and figures["assist_releases"] == 1
    assert figures["assist_force_peak_n"] >= figures["assist_force_p95_n"] >= 0.0


def test_a_new_path_is_planned_off_the_loop_and_the_newest_wins():
    """``request_path``: steps keep their pace while paths arrive every frame; identical paths cost
    nothing; the last path requested is the one followed in the end."""
    import time

    sim = Simulation("flat")
    sim.add("a", _walk(), mode="kinematic")
    t0 = time.perf_counter()
    sim.update("a", trajectory=_walk(0.5))  # a synchronous re-plan, for scale
    sync = time.perf_counter() - t0
    assert not sim.request_path("a", _walk(0.5))  # the path it follows: nothing to do
    worst, last = 0.0, None
    for k in range(40):
        last = _walk(1.0 + 0.01 * k)
        assert sim.request_path("a", last)
        assert not sim.request_path("a", last)  # re-published unchanged: nothing to do
        t0 = time.perf_counter()
        sim.step()
        worst = max(worst, time.perf_counter() - t0)
    assert worst < 0.5 * sync, (worst, sync)  # no step waited for a plan
    for _ in range(100):
        if not sim._pending:
            break
        time.sleep(0.05)
    sim.step()
    assert np.array_equal(sim.pedestrians["a"].trajectory.points, last.points)
    for _ in range(40):
        sim.step()
    assert abs(sim.states()[0].pos[0, 1] - last.points[0, 1]) < 0.1  # walking the newest path
    sim.close()


def test_a_late_background_plan_starts_its_path_afresh():
    """A re-plan that takes over 2 s after its request (a planner busy with a burst of them) counts
    its path's time from ``MAX_PLAN_LAG_S`` before it takes over, not from the request: the body is
    not sent 2 s along its new path at once. The lag is reported."""
    import time

    from pacer_plus_core.runtime.planning import MAX_PLAN_LAG_S

    sim = Simulation("flat")
    sim.add("a", _walk(), mode="kinematic")
    for _ in range(5):
        sim.step()
    collect, sim._collect_plans = sim._collect_plans, lambda: None  # the plan is held back for 2 s
    assert sim.request_path("a", _walk(1.0))
    requested = sim.tick
    for _ in range(60):
        sim.step()
    while not sim._pending["a"].future.done():
        time.sleep(0.02)
    sim._collect_plans = collect
    sim.step()
    p = sim.pedestrians["a"]
    assert p.trajectory.points[0, 1] == 1.0  # the new path took over
    assert p.offset_tick == sim.tick - 1 - round(MAX_PLAN_LAG_S * 30) > requested
    figures = sim.planner.lag_figures()
    assert figures["replans"] == 1 and figures["replans_late"] == 1 and figures["replan_lag_max_s"] >= 2.0, figures
    sim.close()


def _wait_for_plans(sim, steps: int = 400) -> None:
    """Step ``sim`` until no request is pending (the worker plans meanwhile)."""
    import time

    for _ in range(steps):
        if not sim._pending:
            return
        time.sleep(0.02)
        sim.step()
    raise AssertionError("a background plan never came")


def test_new_content_and_new_pedestrians_are_planned_off_the_loop():
    """``request_content`` gives the plan ``update(content=...)`` gives at the same tick, and
    ``request_add`` the one ``add`` gives; neither plans inside ``step``. A content request made
    while a new path is still planning keeps the path; a refused id raises at once."""
    direct, queued = Simulation("flat"), Simulation("flat")
    for sim in (direct, queued):
        sim.add("a", _walk(), mode="kinematic")
        for _ in range(10):
            sim.step()
    direct.update("a", content="wave_right", parts="right_arm")
    assert queued.request_content("a", "wave_right", "right_arm") and queued.pending("a")
    queued.step()  # the plan is not ready within a frame: the old plan goes on
    assert queued.pedestrians["a"].content is None
    _wait_for_plans(queued)
    a, b = direct.pedestrians["a"], queued.pedestrians["a"]
    assert b.content == "wave_right" and b.offset_tick == a.offset_tick
    assert np.array_equal(a.pool.body.pos, b.pool.body.pos) and a.plan_start_tick == b.plan_start_tick
    with pytest.raises(ValueError, match="pedestrian id"):
        queued.request_add("bad id", _walk(1.0))
    queued.request_add("b", _walk(3.0), mode="kinematic", content="wave_left")
    assert "b" not in queued.pedestrians and queued.pending("b")
    _wait_for_plans(queued)
    direct.add("b", _walk(3.0), mode="kinematic", content="wave_left")
    assert np.array_equal(direct.pedestrians["b"].pool.body.pos, queued.pedestrians["b"].pool.body.pos)
    assert "b" in {s.pid for s in queued.states()}
    queued.request_add("c", _walk(4.0), mode="kinematic")
    queued.remove("c")  # before its plan lands: never added
    assert queued.request_path("a", _walk(5.0)) and queued.request_content("a", "wave_left", "left_arm")
    _wait_for_plans(queued)
    p = queued.pedestrians["a"]
    assert "c" not in queued.pedestrians and p.trajectory.points[0, 1] == 5.0 and p.content == "wave_left"
    direct.close()
    queued.close()


def test_arrived_says_when_a_walk_has_ended():
    sim = Simulation("flat")
    sim.add("a", Trajectory.from_waypoints(np.array([[0.0, 0.0], [1.2, 0.0]]), speed=1.2), mode="kinematic")
    steps = 0
    while not sim.arrived("a"):
        sim.step()
        steps += 1
    assert 30 <= steps <= 3 * 30  # a 1 s walk and the plan's tail
    assert sim.request_path("a", Trajectory.from_waypoints(np.array([[1.2, 0.0], [1.2, 2.0]]), speed=1.2))
    assert not sim.arrived("a")  # a new path is pending
    sim.close()


def test_add_many_plans_in_worker_processes_the_same_plans_as_add():
    from pacer_plus_core.runtime.planning import PARALLEL_PLANS_MIN

    rng = np.random.default_rng(3)
    entries = [{"pid": f"p{k}", "trajectory": _walk(rng.uniform(-5, 5), rng.uniform(0.8, 1.5)), "mode": "kinematic",
                "start_time": 0.1 * k} for k in range(PARALLEL_PLANS_MIN)]  # fmt: skip
    entries.append({"pid": "waver", "trajectory": _walk(), "mode": "kinematic", "content": "wave_right"})
    one, many = Simulation("flat"), Simulation("flat")
    for e in entries:
        one.add(**e)
    many.add_many(entries, processes=2)
    assert list(one.pedestrians) == list(many.pedestrians)
    for pid, p in one.pedestrians.items():
        q = many.pedestrians[pid]
        assert p.plan_start_tick == q.plan_start_tick, pid
        theirs = q.pool.frame_arrays()  # (the workers' pools come back through shared memory)
        for name, mine in p.pool.frame_arrays().items():
            assert np.array_equal(mine, theirs[name]), (pid, name)
    for _ in range(60):  # and they run (all have started after 2 s)
        one.step()
        many.step()
    for mine, theirs in zip(one.states(), many.states(), strict=True):
        assert mine.pid == theirs.pid and np.array_equal(mine.pos, theirs.pos)


@pytest.mark.parametrize("count", [120, pytest.param(1000, marks=pytest.mark.slow)])
def test_spawns_and_removes_in_a_row_leave_nothing_behind(untrained, count):
    import threading

    sim = Simulation("flat", policy=untrained, threads=2)
    threads = threading.active_count()
    for k in range(count):
        sim.add(f"p{k % 7}", _walk(0.1 * (k % 5)), mode="physics" if k % 2 else "kinematic")
        if k % 3 == 0:
            sim.request_path(f"p{k % 7}", _walk(1.0 + 0.1 * (k % 5)))
        if k % 10 == 0:
            sim.step()
        sim.remove(f"p{k % 7}")
    assert not sim.pedestrians and not sim.states() and not sim._pending
    sim.close()
    assert threading.active_count() <= threads


def test_a_physics_pedestrians_new_path_blends_its_reference_in(untrained):
    """A new path re-plans a physics pedestrian's reference from where its old one stands (no pose jump
    for the policy or the assist to chase), the new plan's own pose within ``BLEND_S``."""
    from pacer_plus_core.env.references import BLEND_S

    sim = Simulation("flat", policy=untrained)
    sim.add("a", _walk())
    for _ in range(40):
        sim.step()
    p = sim.pedestrians["a"]
    f = sim._frame(p)
    old = p.pool.body.pos[f].copy(), p.pool.hinge[f].copy()
    turn = Trajectory.from_waypoints(np.vstack([p.pos[0, :2], p.pos[0, :2] + [0.0, 6.0]]), speed=1.2)
    sim.update("a", trajectory=turn)
    f = sim._frame(p)
    np.testing.assert_allclose(p.pool.body.pos[f], old[0], atol=1e-9)
    np.testing.assert_allclose(p.pool.hinge[f], old[1], atol=1e-9)
    later = f + int(BLEND_S * cv.CONTROL_HZ) + 1
    plain = pool_from_plans([p.result])
    np.testing.assert_allclose(p.pool.body.pos[later:], plain.body.pos[later:], atol=1e-9)
    assert np.abs(plain.body.pos[f] - old[0]).max() > 0.05  # unblended, the new plan starts elsewhere


def test_a_new_path_that_turns_back_starts_with_a_turn_on_the_spot():
    """``trajectory.turn_first``: a path behind a pedestrian waits ``TURN_IN_PLACE_S`` while it turns,
    one straight ahead starts at once; the runtime applies it to pedestrians already on their feet."""
    from pacer_plus_core import rotations as rot
    from pacer_plus_core.trajectory import TURN_IN_PLACE_S, turn_first

    ahead = _walk()
    assert turn_first(ahead, 0.0) is ahead
    back = turn_first(ahead, math.pi)
    assert back.times[1] - back.times[0] == pytest.approx(TURN_IN_PLACE_S)
    np.testing.assert_allclose(back.points[1], back.points[0])
    assert turn_first(ahead, math.pi / 2).times[1] == pytest.approx(TURN_IN_PLACE_S / 3)  # 45° past the free turn
    assert turn_first(ahead, 0.7) is ahead  # within 45°: a path that continues is walked on
    assert turn_first(ahead, math.pi, turn_s=0.0) is ahead

    sim = Simulation("flat")
    sim.add("a", _walk())
    for _ in range(30 * 8):  # to the end of its path, standing, facing +x
        sim.step()
    start = sim.pedestrians["a"].pos[0, :2].copy()
    sim.update("a", trajectory=Trajectory.from_waypoints(np.vstack([start, start - [6.0, 0.0]]), speed=1.2))
    xy, yaw = [], []
    for _ in range(60):
        sim.step()
        xy.append(sim.pedestrians["a"].pos[0, :2].copy())
        yaw.append(float(rot.heading_angle(sim.pedestrians["a"].rot[0])))
    xy = np.array(xy)
    assert np.linalg.norm(xy[:30] - start, axis=1).max() < 0.35  # turning on the spot for the first second
    assert abs(math.cos(yaw[40])) > 0.9 and math.cos(yaw[40]) < 0  # facing back down -x by then
    assert xy[-1, 0] < start[0] - 0.3  # and walking off along the new path
