import json

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from pacer_plus_core.env.layout import observation_size
from pacer_plus_core.evaluation import Case, SuiteError, aggregate, load_suite, markdown_table, run_case
from pacer_plus_core.policy import Policy, PolicyError
from pacer_plus_core.policy.networks import ActorCritic
from pacer_plus_core.training.config import override, preset, to_dict


def test_standard_suite_covers_the_settings():
    cases = load_suite("standard")
    assert len(cases) >= 8
    assert {c.terrain for c in cases} >= {"flat", "mixed", "curb"}
    assert {c.part for c in cases} >= {"whole", "upper", "left_arm", "right_arm", "confidence"}
    assert min(c.speed for c in cases) < 1.0 <= max(c.speed for c in cases)


def test_street_suite_corners_stops_and_standing_are_planned_on_their_paths():
    """The shipped ``street`` suite: 12 single corners, 3 stops and a stand; the planner follows each
    (the kinematic baseline succeeds), the corner's second leg really turns and standing stays put."""
    cases = {c.name: c for c in load_suite("street")}
    assert len(cases) == 16 and {c.terrain for c in cases.values()} == {"flat"}
    for name in ("corner_90_1p0", "corner_180_0p6", "stop_1p4", "stand"):
        got = run_case(cases[name])
        assert got["success"] and got["traj_error_m"] < 0.1, name
        xy = got["_series"]["root_xy"]
        if name == "corner_90_1p0":
            assert xy[-1, 1] > 3.5 and abs(xy[-1, 0]) < 0.3  # ended on the second leg, 4 m along +y
        if name == "corner_180_0p6":
            assert xy[-1, 0] < -3.5  # came back
        if name in ("stop_1p4", "stand"):
            assert np.ptp(xy[-60:], axis=0).max() < 0.05  # the last 2 s: standing


@pytest.mark.parametrize(
    ("text", "message"),
    [("cases: []", "non-empty"), ("cases:\n  - {speed: 1}", "needs a name"),
     ("cases:\n  - {name: a, terain: flat}", "unknown fields terain"),
     ("cases:\n  - {name: a, terrain: moon}", "terrain"),
     ("cases:\n  - {name: a, joints: [R_Elbo]}", "R_Elbo"), ("cases: [", "not valid YAML")],
)  # fmt: skip
def test_bad_suites_name_file_case_and_field(tmp_path, text, message):
    path = tmp_path / "suite.yaml"
    path.write_text(text)
    with pytest.raises(SuiteError, match=message):
        load_suite(str(path))


def test_kinematic_baseline_case():
    row = run_case(Case(name="short", waypoints=((0, 0), (4, 0)), speed=1.2, duration=4.0, content="wave_right",
                        part="right_arm"))  # fmt: skip
    assert row["success"] and row["traj_error_m"] < 0.1 and row["mpjpe_mm"]["right_arm"] == 0.0
    assert row["mpjpe_mm"]["left_arm"] is None  # not tracked in this case
    agg = aggregate([row])
    assert agg["success_rate"] == 1.0 and "whole" in agg["gmpjpe_mm"]
    assert "| short | True |" in markdown_table({"cases": [row], "aggregate": agg})


def test_a_case_can_be_planned_with_other_planner_settings():
    """``plan_case(case, PlannerConfig(...))`` (planner probes): the defaults unless told otherwise."""
    from pacer_plus_core.evaluation import plan_case
    from pacer_plus_core.planner import PlannerConfig

    case = Case(name="corner", waypoints=((-3, 0), (0, 0), (0, 3)), speed=1.2, duration=7.0, part="whole")
    default = plan_case(case)[3].reference.root_pos
    np.testing.assert_array_equal(plan_case(case, PlannerConfig())[3].reference.root_pos, default)
    slow = plan_case(case, PlannerConfig(max_yaw_rate=1.0))[3].reference.root_pos
    assert np.abs(slow - default).max() > 0.05
    row = run_case(case, planner=PlannerConfig(max_yaw_rate=1.0))
    assert row["frames"] == len(slow)


@pytest.fixture
def random_policy(tmp_path):
    cfg = override(override(preset("cpu"), "ppo.actor_hidden", (16,)), "ppo.critic_hidden", (16,))
    model = ActorCritic(observation_size(True), 69, (16,), (16,))
    tensors = {k: v.half() if v.dtype == torch.float32 else v for k, v in model.state_dict().items()
               if not k.startswith("critic")}  # fmt: skip
    path = tmp_path / "policy.safetensors"
    save_file(tensors, str(path), metadata={"config": json.dumps(to_dict(cfg), default=str), "samples": "0"})
    return path


def test_policy_case_runs_in_mujoco(random_policy):
    row = run_case(Case(name="p", waypoints=((0, 0), (3, 0)), speed=1.0, duration=2.0), Policy(random_policy))
    assert 1 <= row["frames"] <= row["frames_planned"]
    assert row["traj_error_m"] >= 0.0 and isinstance(row["success"], bool)
    # a rollout that stopped early says why; one that ran to the end does not
    assert (row["ended_by"] in ("fall", "tracking", "trajectory")) == (row["frames"] < row["frames_planned"])
    # the diagnostic stop rule: only a fall ends the case, so it runs at least as long
    up = run_case(Case(name="p", waypoints=((0, 0), (3, 0)), speed=1.0, duration=2.0), Policy(random_policy),
                  stops="falls")  # fmt: skip
    assert up["ended_by"] in ("fall", None) and up["frames"] >= row["frames"]
    with pytest.raises(ValueError, match="stops"):
        run_case(Case(name="p", waypoints=((0, 0), (3, 0))), Policy(random_policy), stops="never")


def test_tampered_or_missing_policy(random_policy, tmp_path):
    with pytest.raises(PolicyError, match="no such"):
        Policy(tmp_path / "nope.safetensors")
    data = random_policy.read_bytes()
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(PolicyError, match="unreadable"):
        Policy(bad)


def test_bad_cases_are_reported_and_the_rest_scored(tmp_path):
    from pacer_plus_core.evaluation import run_suite

    cases = [Case(name="nan", waypoints=((0, 0), (float("nan"), 1))),
             Case(name="prompt", waypoints=((0, 0), (3, 0)), content="recite the alphabet backwards in latin"),
             Case(name="file", waypoints=((0, 0), (3, 0)), content=str(tmp_path / "missing.bvh")),
             Case(name="good", waypoints=((0, 0), (3, 0)), duration=3.0)]  # fmt: skip
    report = run_suite(cases)
    errors = {r["case"]: r["error"] for r in report["cases"] if "error" in r}
    assert set(errors) == {"nan", "prompt", "file"}
    assert "NaN" in errors["nan"] and "closest" in errors["prompt"] and "missing.bvh" in errors["file"]
    assert report["aggregate"]["cases"] == 1 and report["aggregate"]["errors"] == 3
    assert report["aggregate"]["success_rate"] == 1.0


def test_evaluation_is_deterministic(random_policy):
    from pacer_plus_core.evaluation import run_suite, strip_series

    cases = [Case(name="a", trajectory_seed=3, speed=1.1, duration=2.0)]
    policy = Policy(random_policy)
    a, b = strip_series(run_suite(cases, policy)), strip_series(run_suite(cases, policy))
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_repeats_perturb_the_start_and_are_reported_per_run(random_policy):
    from pacer_plus_core.evaluation import markdown_table, run_suite, strip_series

    case = Case(name="a", trajectory_seed=3, speed=1.1, duration=2.0)
    policy = Policy(random_policy)
    first = run_case(case, policy, stops="falls")
    again = run_case(case, policy, stops="falls", repeat=0)
    other = run_case(case, policy, stops="falls", repeat=1)
    np.testing.assert_array_equal(first["_series"]["pos"], again["_series"]["pos"])  # repeat 0 is the case itself
    n = min(len(first["_series"]["pos"]), len(other["_series"]["pos"]))
    assert not np.array_equal(first["_series"]["pos"][1:n], other["_series"]["pos"][1:n])
    np.testing.assert_allclose(first["_series"]["pos"][0], other["_series"]["pos"][0])  # the same start pose
    report = strip_series(run_suite([case], policy, stops="falls", repeats=3))
    assert [r["repeat"] for r in report["cases"]] == [0, 1, 2] and report["aggregate"]["cases"] == 3
    assert report["aggregate"]["frames_mean"] == pytest.approx(np.mean([r["frames"] for r in report["cases"]]))
    assert "a #2" in markdown_table(report)
    assert "repeat" not in strip_series(run_suite([case], policy, stops="falls"))["cases"][0]
    with pytest.raises(ValueError, match="repeats"):
        run_suite([case], None, repeats=2)


def test_eval_assist_flag_runs_the_policy_assisted_and_says_so(random_policy, tmp_path, capsys):
    """``pacer-plus eval --assist X``: the pelvis assist is applied, reported per row and in the table."""
    from pacer_plus_core.cli import main

    suite = tmp_path / "s.yaml"
    suite.write_text("cases:\n  - {name: a, waypoints: [[0, 0], [3, 0]], speed: 1.0, duration: 2.0}\n")
    base = ["eval", "--policy", str(random_policy), "--suite", str(suite), "--stops", "falls"]
    assert main([*base, "--json"]) == 0  # the file's own assist (the cpu preset's 1.0)
    trained = json.loads(capsys.readouterr().out)
    assert trained["assist"] == 1.0 and trained["cases"][0]["assist_force_n"] > 0.0
    assert trained["physics"] == {"substeps": 8, "contact_timeconst": 0.006, "refsafe": False,
                                  "solver": "newton"}  # the file's own
    row = trained["cases"][0]  # every disclosed figure of the assist, consistent with each other
    assert row["assist_force_peak_n"] >= row["assist_force_p95_n"] > 0.0 and 0.0 < row["assist_duty"] <= 1.0
    assert row["assist_force_bw"] == pytest.approx(row["assist_force_n"] / (68.0 * 9.81), rel=0.05)
    assert main([*base, "--assist", "0", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["assist"] == 0.0 and plain["cases"][0]["assist_force_n"] == 0.0
    assert main([*base, "--assist", "0.5", "--json"]) == 0
    helped = json.loads(capsys.readouterr().out)
    assert helped["assist"] == 0.5 and helped["cases"][0]["assist_force_n"] > 0.0
    assert main([*base, "--assist", "0.5"]) == 0
    table = capsys.readouterr().out
    assert "Assisted: assist scale 0.5" in table and "of body weight" in table and "p95" in table
    with pytest.raises(SystemExit) as exc:  # out of range: rejected where the flag is parsed
        main([*base, "--assist", "2"])
    assert exc.value.code == 2 and "argument --assist" in capsys.readouterr().err
    assert main(["eval", "--kinematic", "--suite", str(suite), "--assist", "0.5"]) == 2
