import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pacer_plus_core.cli import main
from pacer_plus_core.cli.args import Number


def test_humanoid_json_summary_and_files(tmp_path, capsys):
    mjcf, urdf = tmp_path / "body.xml", tmp_path / "body.urdf"
    rc = main(["humanoid", "--height", "1.72", "--mass", "68", "--sex", "female",
               "--mjcf", str(mjcf), "--urdf", str(urdf), "--json"])  # fmt: skip
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("total_mass_kg", "stature_m", "pelvis_height_m", "dof", "bodies"):
        assert key in out
    assert out["dof"] == 69 and out["bodies"] == 24
    assert out["total_mass_kg"] == pytest.approx(68.0, rel=0.01)
    assert out["stature_m"] == pytest.approx(1.72, rel=0.01)
    assert mjcf.read_text().startswith("<mujoco") and "<robot" in urdf.read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--height", "2.5"], "1.2-2.2 m"), (["--height", "1.0"], "1.2-2.2 m"),
     (["--mass", "250"], "30-200 kg"), (["--sex", "x"], "male, female")],
)  # fmt: skip
def test_humanoid_rejects_invalid_values_with_one_line(args, message, capsys):
    assert main(["humanoid", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_humanoid_png(tmp_path):
    png = tmp_path / "body.png"
    assert main(["humanoid", "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_console_script_runs():
    exe = Path(sys.executable).parent / "pacer-plus"
    assert exe.exists(), "pacer-plus console script not installed beside the interpreter"
    proc = subprocess.run([str(exe), "humanoid", "--json"], capture_output=True, text=True, check=True)
    assert json.loads(proc.stdout)["dof"] == 69


def test_motion_list_json(capsys):
    assert main(["motion", "list", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = {c["name"] for c in out["clips"]}
    assert {"dm_walk", "wave_right"} <= names and out["count"] == len(out["clips"])
    assert main(["motion", "list", "--category", "gesture", "--json"]) == 0
    assert all(c["category"] == "gesture" for c in json.loads(capsys.readouterr().out)["clips"])


def test_motion_import_json_and_out(tmp_path, capsys):
    import numpy as np

    src = tmp_path / "amass.npz"
    np.savez(src, poses=np.zeros((20, 72)), trans=np.zeros((20, 3)), mocap_framerate=60.0)
    out = tmp_path / "clip.npz"
    assert main(["motion", "import", str(src), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("frames", "fps", "duration_s", "mean_root_speed_mps", "foot_skating", "penetration_mm"):
        assert key in report
    assert report["fps"] == 30.0 and report["frames"] == 10 and out.exists()
    assert main(["motion", "import", str(out), "--json"]) == 0  # our own format reads back
    assert json.loads(capsys.readouterr().out)["frames"] == 10


def test_motion_import_bad_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT")
    assert main(["motion", "import", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "broken.bvh" in err and "Traceback" not in err


def test_motion_from_text_json(capsys):
    assert main(["motion", "from-text", "talk on the phone with the left hand", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["clip"] == "phone_call_left" and "L_Elbow" in out["joints"] and out["score"] > 0.5
    assert main(["motion", "from-text", "recite poetry in latin backwards"]) == 2
    assert "closest" in capsys.readouterr().err


def test_plan_json(tmp_path, capsys):
    out = tmp_path / "ref.npz"
    rc = main(["plan", "--path", "0,0;8,0;8,6", "--speed", "1.3", "--content", "wave_right",
               "--parts", "right_arm", "--out", str(out), "--json"])  # fmt: skip
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("root_error_mean_m", "root_error_max_m", "foot_skating", "jitter", "ms_per_frame"):
        assert key in report
    assert report["root_error_mean_m"] < 0.15 and report["content"] == "wave_right"
    assert "R_Elbow" in report["content_joints"] and out.exists()


def test_plan_path_smoothing_flag(capsys):
    """``--path-smoothing`` reaches the planner: 0 (the corner as given) plans another reference than the
    default's smoothed path."""
    path = ["plan", "--path=-4,0;0,0;-3.97,-0.56", "--speed", "1.3", "--json"]
    errs = []
    for extra in ([], ["--path-smoothing", "0"]):
        assert main([*path, *extra]) == 0
        errs.append(json.loads(capsys.readouterr().out)["root_error_mean_m"])
    assert errs[0] != errs[1]


def test_plan_help_states_the_planners_smoothing_default(capsys):
    from pacer_plus_core.planner import PlannerConfig

    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"default {PlannerConfig().path_smoothing:g}, PlannerConfig.path_smoothing" in text


@pytest.mark.parametrize(("args", "message"), [(["--path", "0,0;nan,1"], "NaN"), (["--path", "0,0,1"], "--path"),
                                               (["--path", "0,0;1,0", "--parts", "tail"], "unknown --parts"),
                                               (["--path", "0,0;1,0", "--path-smoothing", "nan"], "--path-smoothing")])
def test_plan_bad_input_exits_2(args, message, capsys):
    try:
        rc = main(["plan", *args])
    except SystemExit as exc:  # rejected by the parser itself (a number out of its flag's range)
        rc = exc.code
    assert rc == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
def test_bench_env_json(capsys):
    assert main(["bench", "env", "--envs", "8", "--seconds", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["control_steps_per_s"] > 0 and set(out["us_per_env_step"]) >= {"physics", "observations", "rewards"}


def test_eval_json_keys(tmp_path, capsys):
    suite = tmp_path / "s.yaml"
    suite.write_text("cases:\n  - {name: a, waypoints: [[0, 0], [3, 0]], speed: 1.0, duration: 3.0}\n")
    assert main(["eval", "--kinematic", "--suite", str(suite), "--out", str(tmp_path / "o"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    agg = report["aggregate"]
    for key in ("success_rate", "traj_error_m", "fs_mm", "fl_mm", "vel_err", "acc_err"):
        assert key in agg
    for key in ("mpjpe_mm", "gmpjpe_mm"):
        assert set(agg[key]) == {"whole", "upper", "left_arm", "right_arm"}
    assert (tmp_path / "o" / "table.md").exists() and report["cases"][0]["case"] == "a"


def test_bench_runtime_json(capsys):
    assert main(["bench", "runtime", "--pedestrians", "1,2", "--kinematic", "3", "--seconds", "0.5", "--seed", "7",
                 "--json"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["seed"] == 7
    assert [(r["mode"], r["pedestrians"]) for r in out["results"]] == [("physics", 1), ("physics", 2), ("kinematic", 3)]
    assert all(r["realtime_factor"] > 0 and {"physics", "inference", "planner", "paths", "io"} <= set(r["seconds"])
               for r in out["results"])  # fmt: skip


def test_train_init_keeps_an_assist_the_config_names(tmp_path):
    """``train --init``: the assist of a YAML config or of ``--set env.assist`` wins over the source's."""
    from pacer_plus_core.training.config import named_keys

    named, silent = tmp_path / "a.yaml", tmp_path / "b.yaml"
    named.write_text("base: cpu\nenv:\n  assist: 0.4\n")
    silent.write_text("base: cpu\nenv:\n  pool_plans: 8\n")
    assert "env.assist" in named_keys(str(named), []) and "env.assist" in named_keys("cpu", ["env.assist=0.2"])
    assert "env.assist" not in named_keys(str(silent), ["ppo.lr=1e-4"]) and not named_keys("cpu", [])
    assert named_keys(str(silent), ["ppo.lr=1e-4"]) == {"env.pool_plans", "ppo.lr"}
    assert "env.assist" in named_keys(str(Path(__file__).parents[1] / "training/configs/physics_assist.yaml"), [])


@settings(max_examples=200, deadline=None)
@given(text=st.one_of(st.text(max_size=12), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                      st.integers(-10**12, 10**12).map(str)),
       lo=st.sampled_from([None, 0.0, 1.0]), hi=st.sampled_from([None, 5.0, 3600.0]), integer=st.booleans(),
       lo_open=st.booleans())  # fmt: skip
def test_number_arguments_are_finite_and_in_range_or_rejected_in_one_line(text, lo, hi, integer, lo_open):
    t = Number(lo, hi, lo_open=lo_open, integer=integer)
    try:
        v = t(text)
    except argparse.ArgumentTypeError as exc:
        assert "\n" not in str(exc) and repr(text) in str(exc) and str(exc).startswith("must be ")
        return
    assert math.isfinite(v) and isinstance(v, int if integer else float)
    assert (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)


@pytest.mark.parametrize("argv,flag", [(["sumo", "--duration", "nan"], "--duration"),
                                       (["sumo", "--seed", "-3"], "--seed"),
                                       (["demo", "--pedestrians", "0"], "--pedestrians"),
                                       (["eval", "--assist", "2"], "--assist"),
                                       (["bench", "runtime", "--threads", "inf"], "--threads"),
                                       (["plan", "--path", "0,0;1,0", "--speed", "-1"], "--speed")])  # fmt: skip
def test_a_bad_number_is_rejected_before_any_work_naming_its_flag(argv, flag, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and err[-1].startswith(f"pacer-plus {argv[0]}") and f"argument {flag}" in err[-1]
