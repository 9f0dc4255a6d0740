import json
from pathlib import Path

from pacer_plus_core.cli import main


def test_demo_cli(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--pedestrians", "2", "--seconds", "2", "--policy", "none", "--json",
                 "--no-progress"]) == 0  # fmt: skip
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "KINEMATIC" in captured.err  # the fallback is said loudly
    for key in ("pedestrians", "sim_seconds", "wall_seconds", "realtime_factor", "falls", "bag"):
        assert key in summary
    assert summary["pedestrians"] == 2 and summary["sim_seconds"] == 2.0 and summary["modes"]["kinematic"] == 2
    assert (Path(summary["bag"]) / "metadata.yaml").is_file()
    assert Path(summary["video"]).read_bytes()[:3] == b"GIF"


def test_run_mp4_video(tmp_path, capsys):
    video = tmp_path / "v.mp4"
    assert main(["run", "wave_at_car", "--out", str(tmp_path), "--seconds", "1", "--policy", "none", "--video",
                 str(video), "--no-progress"]) == 0  # fmt: skip
    assert video.stat().st_size > 1000 and video.read_bytes()[4:8] == b"ftyp"
