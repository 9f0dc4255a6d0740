import json
import subprocess
import sys
from pathlib import Path

import pytest

from pacer_plus_core.cli import main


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
