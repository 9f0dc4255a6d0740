"""With ``--json``, every subcommand's standard output is exactly one JSON document (progress and
logs go to standard error), run as a user runs it: the installed ``pacer-plus`` in a subprocess
(``bench reliability``: ``tests/test_reliability.py``)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pacer_plus_core.tracks.synthetic import scene, write_csv

EXE = Path(sys.executable).parent / "pacer-plus"


def _json(args: list[str], cwd: Path, timeout: float = 300) -> dict:
    proc = subprocess.run([str(EXE), *args, "--json"], capture_output=True, text=True, cwd=cwd, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc, end = json.JSONDecoder().raw_decode(proc.stdout.lstrip())
    assert not proc.stdout.lstrip()[end:].strip(), proc.stdout[:500]  # one document and nothing else on stdout
    return doc


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    doc = _json(["run", "crossing", "--policy", "none", "--seconds", "2", "--out", str(out), "--no-progress"], out)
    return Path(doc["bag"])


CASES = {
    "humanoid": ["humanoid"],
    "motion list": ["motion", "list"],
    "plan": ["plan", "--path=0,0;3,0", "--speed", "1.2"],
    "eval": ["eval", "--kinematic", "--cases", "flat_walk_normal", "--out", "{tmp}/eval"],
    "bench env": ["bench", "env", "--envs", "4", "--seconds", "1"],
    "bench runtime": ["bench", "runtime", "--pedestrians", "1", "--kinematic", "2", "--seconds", "0.5"],
    "demo": ["demo", "--policy", "none", "--pedestrians", "2", "--seconds", "2", "--out", "{tmp}/demo",
             "--no-progress"],
    "train": ["train", "--config", "cpu", "--out", "{tmp}/train", "--max-samples", "64"],
    "sumo": ["sumo", "--town", "grid", "--duration", "2", "--policy", "none", "--out", "{tmp}/sumo", "--no-progress"],
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CASES))
def test_one_json_document(name, tmp_path):
    doc = _json([a.replace("{tmp}", str(tmp_path)) for a in CASES[name]], tmp_path)
    assert isinstance(doc, dict) and doc


def test_replay_and_bag_repair_json(tmp_path, bag):
    observed, _ = scene(seed=0, walkers=1, duration=6.0)
    csv = write_csv(observed, tmp_path / "t.csv")
    doc = _json(["replay", str(csv), "--mode", "kinematic", "--out", str(tmp_path / "replay"), "--no-progress"],
                tmp_path)  # fmt: skip
    assert doc["tracks"] == len(observed)
    fixed = _json(["bag", "repair", str(bag), str(tmp_path / "fixed")], tmp_path)
    assert fixed["messages"] > 0
