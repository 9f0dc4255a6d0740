"""Runtime processes: a scenario split over two processes records the same bag as one process."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader

from pacer_plus_core.humanoid.body import BodyParams
from pacer_plus_core.policy import Policy
from pacer_plus_core.runtime.scenario import parse_scenario
from pacer_plus_core.runtime.session import DEFAULT_POLICY, run_session
from pacer_plus_core.runtime.shards import ShardedSimulation
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.trajectory import Trajectory

SCENARIO = """
name: shards
terrain: flat
duration: 2.0
pedestrians:
  - id: a
    path: [[0, 0], [6, 0]]
  - id: b
    path: [[0, 2], [6, 2]]
    body: {height: 1.6, mass: 55}
  - id: c
    path: [[0, 4], [6, 4]]
    mode: kinematic
  - id: d
    path: [[0, 6], [6, 6]]
    start: 0.5
    end: 1.5
"""


def _joint_states(bag: Path) -> dict[str, np.ndarray]:
    out: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("/joint_states")]
        for c, _, raw in reader.messages(connections=conns):
            out.setdefault(c.topic, []).append(np.array(reader.deserialize(raw, c.msgtype).position))
    return {k: np.array(v) for k, v in out.items()}


def _topics(bag: Path) -> dict[str, int]:
    with AnyReader([bag]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


@pytest.mark.skipif(not DEFAULT_POLICY.is_file(), reason="no shipped policy")
def test_two_processes_record_what_one_does(tmp_path):
    scenario = parse_scenario(yaml.safe_load(SCENARIO))
    policy = Policy(DEFAULT_POLICY)
    one = run_session(scenario, policy, tmp_path / "one", progress=False)
    two = run_session(scenario, policy, tmp_path / "two", progress=False, processes=2)
    assert (one["processes"], two["processes"]) == (1, 2)
    for key in ("pedestrians", "sim_seconds", "falls", "messages", "modes", "warnings", "interrupted"):
        assert one[key] == two[key], key
    assert one["modes"] == {"physics": 3, "kinematic": 1}
    # the same pedestrians on the same paths: the physics differs only by inference batches' rounding
    assert two["assist_force_n"] == pytest.approx(one["assist_force_n"], rel=0.02)
    assert set(two["stage_seconds"]) == set(one["stage_seconds"]) and two["stage_seconds"]["physics"] > 0
    assert _topics(Path(one["bag"])) == _topics(Path(two["bag"]))
    a, b = _joint_states(Path(one["bag"])), _joint_states(Path(two["bag"]))
    assert set(a) == {f"/pedestrians/{p}/joint_states" for p in "abcd"}
    for topic in a:
        assert a[topic].shape == b[topic].shape
        assert np.abs(a[topic] - b[topic]).max() < 1e-3, topic


def test_a_refused_pedestrian_raises_in_the_caller_adds_none_and_the_workers_stop():
    sim = ShardedSimulation(make_terrain("flat"), processes=2)
    procs = list(sim._procs)
    walk = Trajectory.from_waypoints(np.array([[0.0, 0.0], [4.0, 0.0]]), speed=1.0)
    try:
        with pytest.raises(ValueError, match="pedestrian id"):  # the worker's own error, in one line
            sim.add_many([{"pid": "ok", "trajectory": walk, "mode": "kinematic"},
                          {"pid": "bad id", "trajectory": walk, "mode": "kinematic"}])  # fmt: skip
        sim.add_many([{"pid": "k", "trajectory": walk, "mode": "kinematic", "body": BodyParams(height=1.8)},
                      {"pid": "m", "trajectory": walk, "mode": "kinematic"}])  # fmt: skip
        sim.step()
        assert sorted(s.pid for s in sim.states()) == ["k", "m"]  # "ok" went with its refused batch
        assert sim.pedestrians["k"].body.height == 1.8 and sim.mode_of("m").value == "kinematic"
        sim.remove("k")
        sim.step()
        assert [s.pid for s in sim.states()] == ["m"] and sim.time == pytest.approx(2 / 30)
    finally:
        sim.close()
    assert not any(p.is_alive() for p in procs)
    sim.close()  # twice is fine
