"""Track logs replayed as pedestrians: readers (and their errors), conversion, the kinematic replay."""

import json

import numpy as np
import pytest
import yaml

from pacer_plus_core.runtime.scenario import load_scenario
from pacer_plus_core.runtime.session import run_session
from pacer_plus_core.tracks import Track, TrackConfig, TrackError, read_tracks, to_trajectories
from pacer_plus_core.tracks.replay import replay_scenario
from pacer_plus_core.tracks.synthetic import scene, write_csv


def _write_eth(tracks, path, fps=25.0):
    rows = sorted((round(float(t) * fps), tr.tid, x, y) for tr in tracks for t, (x, y) in zip(tr.t, tr.xy, strict=True))
    ids = {tid: k + 1 for k, tid in enumerate(sorted({r[1] for r in rows}))}
    path.write_text("".join(f"{f:.1f} {ids[i]:.1f} {x:.4f} 0.0 {y:.4f} 0.0 0.0 0.0\n" for f, i, x, y in rows))
    return ids


def _write_trajnet(tracks, path, fps=2.5):
    lines = [json.dumps({"scene": {"id": 0, "p": 1, "s": 0, "e": 40, "fps": fps, "tag": 1}})]
    lines += [json.dumps({"track": {"f": round(float(t) * fps), "p": tr.tid, "x": float(x), "y": float(y)}})
              for tr in tracks for t, (x, y) in zip(tr.t, tr.xy, strict=True)]  # fmt: skip
    path.write_text("\n".join(lines) + "\n")


def test_the_three_formats_read_the_same_tracks(tmp_path):
    observed, _ = scene(1)
    a = read_tracks(write_csv(observed, tmp_path / "t.csv"), "csv")
    ids = _write_eth(observed, tmp_path / "obsmat.txt")
    b = read_tracks(tmp_path / "obsmat.txt", "eth", fps=25.0)
    _write_trajnet(observed, tmp_path / "t.ndjson")
    c = read_tracks(tmp_path / "t.ndjson", "trajnet")
    by = {tr.tid: tr for tr in a}
    assert len(a) == len(b) == len(c) == len(observed)
    for tr in observed:
        for got in (by[tr.tid], next(x for x in b if x.tid == str(ids[tr.tid])), next(x for x in c if x.tid == tr.tid)):
            np.testing.assert_allclose(got.t, tr.t, atol=1e-3)
            np.testing.assert_allclose(got.xy, tr.xy, atol=1e-3)


@pytest.mark.parametrize(("fmt", "text", "line", "field"), [
    ("csv", "time,id,x,y\n0,a,1,2\n", 1, "header"),
    ("csv", "t,id,x,y\n0,a,1,2\n0.4,a,abc,2\n", 3, "x"),
    ("csv", "t,id,x,y\n0,a,1\n", 2, "row"),
    ("eth", "1 1 0.0 0.0 1.0 0 0\n", 1, "row"),
    ("eth", "1 1 0.0 0.0 1.0 0 0 0\n2 1 nan 0.0 1.0 0 0 0\n", 2, "pos_x"),
    ("eth", "garbage in here\n", 1, "row"),
    ("trajnet", '{"track": {"f": 0, "p": 1, "x": 0, "y": 0}}\n{oops\n', 2, "record"),
    ("trajnet", '{"track": {"f": 0, "p": 1, "x": 0}}\n', 1, "track.y"),
    ("trajnet", '{"track": {"f": 0, "p": 1, "x": "left", "y": 0}}\n', 1, "track.x"),
])  # fmt: skip
def test_malformed_files_are_named_by_file_line_and_field(tmp_path, fmt, text, line, field):
    path = tmp_path / f"bad.{fmt}"
    path.write_text(text)
    with pytest.raises(TrackError) as err:
        read_tracks(path, fmt)
    msg = str(err.value)
    assert msg.startswith(f"{path}:{line}: {field}:") and "\n" not in msg, msg


def test_stops_are_kept_gaps_bridged_long_gaps_split_and_speeds_clamped():
    observed, _truth = scene(2)
    paths, warnings = to_trajectories(observed)
    by = {p.pid: p for p in paths}
    assert set(by) == {tr.tid for tr in observed}  # the 1.2 s occlusions are bridged: one piece each
    stand = by["stand"]
    assert stand.standing and np.ptp(stand.trajectory.points, axis=0).max() < 0.05  # no creeping
    t, p = by["stopgo"].trajectory.times, by["stopgo"].trajectory.points
    still = p[(t > 5.0) & (t < 7.0)]
    assert np.ptp(still, axis=0).max() < 0.01  # stands still where the person stood
    assert not warnings
    t = np.concatenate([np.arange(0, 4, 0.4), np.arange(9, 13, 0.4)])  # a 5 s gap: two people
    fast = np.concatenate([np.zeros(10), np.arange(10) * 2.0])  # and 5 m/s after it
    pieces, warnings = to_trajectories([Track("x", t, np.stack([np.arange(20) * 0.4, fast], 1))])
    assert [p.pid for p in pieces] == ["x.0", "x.1"] and pieces[1].start == pytest.approx(9.0)
    assert any("track x.1" in w and "clamped" in w for w in warnings)
    speed = np.linalg.norm(np.diff(pieces[1].trajectory.points, axis=0), axis=1) / np.diff(pieces[1].trajectory.times)
    assert speed.max() <= 2.5 + 1e-6


def test_transform_window_and_limit():
    tr = Track("a", np.arange(0, 10, 0.5), np.stack([np.arange(20) * 0.5, np.zeros(20)], 1))
    cfg = TrackConfig(transform=(10.0, -2.0, np.pi / 2, 2.0), window=(2.0, 6.0), max_tracks=1, smooth_s=0.0)
    (p,), _ = to_trajectories([tr, Track("b", tr.t, tr.xy)], cfg)
    assert p.pid == "a" and p.start == pytest.approx(0.0) and p.trajectory.duration == pytest.approx(4.0)
    np.testing.assert_allclose(p.trajectory.points[0], [10.0, 2.0], atol=1e-9)  # (2, 0): x2, +90°, +(10, -2)
    with pytest.raises(TrackError, match="window"):
        to_trajectories([tr], TrackConfig(window=(100.0, 200.0)))


def test_kinematic_replay_follows_the_noise_free_tracks(tmp_path):
    """Noise 5 cm at 2.5 Hz, gaps, a stop, a group, a standing person: pelvis within 0.10 m mean and
    0.30 m max of the truth, standing drift < 5 cm, no fall, every pedestrian in the bag."""
    observed, truth = scene(0)
    paths, _ = to_trajectories(observed)
    scenario = replay_scenario(paths)
    seen: dict[str, list] = {}

    def observe(t, states):
        for s in states:
            seen.setdefault(s.pid, []).append((t, *s.pos[0, :2]))

    summary = run_session(scenario, None, tmp_path, progress=False, observer=observe)
    assert summary["falls"] == 0 and summary["pedestrians"] == len(truth)
    for tr in truth:
        a = np.array(seen[tr.tid])
        a = a[(a[:, 0] >= 0.5) & (a[:, 0] <= tr.t[-1] - 0.5)]  # inside the observed span
        ref = np.stack([np.interp(a[:, 0], tr.t, tr.xy[:, 0]), np.interp(a[:, 0], tr.t, tr.xy[:, 1])], 1)
        err = np.linalg.norm(a[:, 1:] - ref, axis=1)
        assert err.mean() < 0.10 and err.max() < 0.30, (tr.tid, err.mean(), err.max())
    still = np.array(seen["stand"])[:, 1:]
    assert np.linalg.norm(still - still[0], axis=1).max() < 0.05


def test_replay_cli_reports_and_writes_a_scenario_that_runs(tmp_path, capsys):
    from pacer_plus_core.cli import main

    observed, _ = scene(3, walkers=2, duration=6.0)
    csv = write_csv(observed, tmp_path / "t.csv")
    out, yml = tmp_path / "out", tmp_path / "replay.yaml"
    assert main(["replay", str(csv), "--out", str(out), "--scenario-out", str(yml), "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("tracks", "pedestrians", "path_error_mean_m", "path_error_max_m", "falls", "sim_seconds",
                "realtime_factor", "bag", "warnings"):
        assert key in summary, key
    assert summary["tracks"] == summary["pedestrians"] == len(observed) and summary["path_error_mean_m"] < 0.1
    two = tmp_path / "two"  # the same replay over two runtime processes: the same scores and messages
    assert main(["replay", str(csv), "--out", str(two), "--processes", "2", "--json", "--no-progress"]) == 0
    split = json.loads(capsys.readouterr().out)
    assert split["processes"] == 2 and split["messages"] == summary["messages"]
    assert (split["path_error_mean_m"], split["path_error_max_m"]) == (summary["path_error_mean_m"],
                                                                       summary["path_error_max_m"])  # fmt: skip
    again = load_scenario(yml)  # editable and re-runnable with pacer-plus run
    assert {p.pid for p in again.pedestrians} == {tr.tid for tr in observed}
    assert yaml.safe_load(yml.read_text())["terrain"]["size"] >= 10.0
    bad = tmp_path / "bad.csv"
    bad.write_text("t,id,x,y\n0,a,1,oops\n")
    assert main(["replay", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2: y:" in err and "Traceback" not in err
