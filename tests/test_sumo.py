"""SUMO co-simulation: each run in its own process (libsumo: one simulation per process), killed by PID
(SIGKILL) if it hangs past a hard timeout."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

pytest.importorskip("libsumo")
POLICY = Path(__file__).resolve().parents[1] / "pacer_plus_core" / "policy" / "data" / "pedestrian.safetensors"


def _run(args, timeout=300):
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()  # SUMO ignores SIGTERM when hung; libsumo runs inside this process
        proc.communicate()
        raise AssertionError(f"hung past {timeout} s; killed pid {proc.pid}") from None
    return proc.returncode, out, err


def _script(body: str, tmp_path: Path):
    return _run([sys.executable, "-c", textwrap.dedent(body)], timeout=300)


@pytest.fixture(scope="module")
def town(tmp_path_factory):
    from pacer_plus_core.sumo.town import make_town

    return make_town(tmp_path_factory.mktemp("town"), seed=42)


def test_seed_42_town_survives(town, tmp_path):
    """The CLI on the 4x4 town with 50 cars and 50 pedestrians: taken-over pedestrians, no SUMO error, the
    positions SUMO holds equal the bodies' pelvis positions, a readable bag with vehicles and bodies.

    Bodies are kinematic here; ``test_level_of_detail_rings`` checks the same bound for physics bodies."""
    rc, out, err = _run([sys.executable, "-m", "pacer_plus_core.cli", "sumo", "--duration", "20", "--physics-radius",
                         "90", "--policy", "none", "--out", str(tmp_path), "--json", "--no-progress"])  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out)
    for key in ("sumo_agents", "physics_pedestrians", "handovers", "contacts", "errors", "realtime_factor"):
        assert key in s
    assert s["errors"] == 0 and s["sumo_agents"] == 100 and s["physics_pedestrians"] >= 1
    assert s["position_error_max_m"] <= 0.05
    with AnyReader([Path(s["bag"])]) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    assert topics["/sumo/markers"] == 20 * 30 and any(t.endswith("/joint_states") for t in topics)


def test_level_of_detail_rings(town, tmp_path):
    """Physics near the focus, full-body kinematic in a wider ring, switched in place as people move."""
    rc, out, err = _run([sys.executable, "-m", "pacer_plus_core.cli", "sumo", "--duration", "30", "--physics-radius",
                         "60", "--kinematic-radius", "120", "--max-physics", "3", "--policy", str(POLICY), "--out",
                         str(tmp_path), "--json", "--no-progress"])  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out)
    assert s["errors"] == 0 and 1 <= s["physics_pedestrians"] <= 3 and s["kinematic_pedestrians"] >= 3, s
    assert s["mode_switches"] >= 1, s
    assert s["position_error_max_m"] <= 0.05, s  # SUMO holds each physics body's pelvis position
    # falls and the assist are reported as run reports them
    for key in ("falls", "assist", "assist_force_n", "assist_force_p95_n", "assist_force_peak_n", "assist_force_bw",
                "assist_duty", "assist_releases"):
        assert key in s, key
    assert s["assist_force_n"] is not None and s["assist_force_n"] >= 0.0
    with AnyReader([Path(s["bag"])]) as reader:  # every taken-over body and its path, as run's bag has them
        topics = {c.topic for c in reader.connections}
    bodies = {t.split("/")[2] for t in topics if t.endswith("/joint_states")}
    assert bodies and all(f"/pedestrians/{b}/robot_description" in topics and f"/pedestrians/{b}/path" in topics
                          for b in bodies)  # fmt: skip


def test_route_ahead_starts_at_the_person():
    """The trajectory of a taken-over person starts where it is, never behind it on its lane."""
    import numpy as np

    from pacer_plus_core.sumo.network import ahead_of as _ahead_of

    lane = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    np.testing.assert_array_equal(_ahead_of(lane, np.array([3.0, 0.5])), lane[1:])
    np.testing.assert_array_equal(_ahead_of(lane, np.array([10.3, 4.0])), lane[2:])
    np.testing.assert_array_equal(_ahead_of(lane[::-1], np.array([3.0, 0.5])), lane[:1])
    assert len(_ahead_of(lane, np.array([10.0, 12.0]))) == 0


def test_hand_back_is_clean(town, tmp_path):
    """Take pedestrians over, then move the focus away: every one is handed back with a routable walk,
    and SUMO keeps walking them (no "Disconnected walk", no error)."""
    rc, out, err = _script(f"""
        import json
        from pathlib import Path
        import numpy as np
        from pacer_plus_core.sumo.bridge import BridgeConfig, SumoBridge
        b = SumoBridge(BridgeConfig(Path({str(town)!r}), physics_radius=90.0, seed=42))
        for _ in range(20 * 30):
            b.step()
        taken = b.stats.handovers_in
        b.focus = np.array([1e4, 1e4])  # everyone is now far from the focus
        for _ in range(10 * 30):
            b.step()
        st = b.stats
        walking = [p for p in ["ped%d" % i for i in range(50)] if p in b.ls.person.getIDList()]
        print(json.dumps({{"in": taken, "out": st.handovers_out, "clean": st.clean_handovers_out,
                          "errors": st.errors, "owned": len(b.owned), "running": b.running,
                          "walking": len(walking)}}))
        b.close()
    """, tmp_path)  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out.strip().splitlines()[-1])
    assert s["in"] >= 1 and s["out"] == s["in"] and s["clean"] == s["out"], s
    assert not s["errors"] and s["owned"] == 0 and s["running"] and s["walking"] >= 40, s


def test_bad_network_fails_clearly_with_a_closed_bag(tmp_path):
    bad = tmp_path / "bad.net.xml"
    bad.write_text("<net><edge id='x'")
    cfg = tmp_path / "bad.sumocfg"
    cfg.write_text(f'<configuration><input><net-file value="{bad}"/></input></configuration>')
    rc, out, err = _script(f"""
        from pathlib import Path
        from pacer_plus_core.sumo.bridge import BridgeConfig, SumoError
        from pacer_plus_core.sumo.cosim import run_cosim
        try:
            run_cosim(BridgeConfig(Path({str(cfg)!r})), 5.0, Path({str(tmp_path / 'out')!r}))
        except SumoError as exc:
            print("ERROR:", exc)
    """, tmp_path)  # fmt: skip
    assert rc == 0 and "ERROR:" in out and "not a readable SUMO network" in out, (out, err[-1500:])
    with AnyReader([tmp_path / "out" / "bag"]) as reader:
        assert reader.message_count >= 1  # /tf_static
    rc, _, err = _run([sys.executable, "-m", "pacer_plus_core.cli", "sumo", "--net", str(bad), "--out",
                       str(tmp_path / "cli"), "--no-progress"])  # fmt: skip
    assert rc == 2 and "error:" in err


@pytest.mark.parametrize("change", ["far", "nan", "offset", "width"])
def test_hostile_network_values_are_rejected_naming_the_problem(town, tmp_path, change):
    """A junction 1e6 m away (its ground would be a height field the size of a country), NaN coordinates,
    a one-number netOffset or a NaN lane width: one line, not a MemoryError or NaN terrain."""
    import re

    from pacer_plus_core.sumo.network import SumoError, net_file_of, read_network

    text = net_file_of(town).read_text()
    junction = r'(<junction id="[^"]*" type="[^"]*" x='
    text = {"far": lambda t: re.sub(junction + r'")[^"]*"', r'\g<1>1000000.0"', t, count=1),
            "nan": lambda t: re.sub(junction + r'"[^"]*" y=")[^"]*"', r'\g<1>nan"', t, count=1),
            "offset": lambda t: re.sub(r'netOffset="[^"]*"', 'netOffset="5.0"', t, count=1),
            "width": lambda t: re.sub(r'(<lane id="[^"]*" index="0" )', r'\g<1>width="nan" ', t, count=1)}[change](text)
    (tmp_path / "n.net.xml").write_text(text)
    cfg = tmp_path / "n.sumocfg"
    cfg.write_text('<configuration><input><net-file value="n.net.xml"/></input></configuration>')
    with pytest.raises(SumoError) as err:
        read_network(cfg)
    msg = str(err.value)
    assert "\n" not in msg and "n.net.xml" in msg, msg
    assert {"far": "spans more than", "nan": "not finite", "offset": "netOffset", "width": "lane width"}[change] in msg
    assert read_network(town).getNodes()  # the unchanged town reads


def test_a_network_that_crashes_sumo_is_refused_without_crashing_us(tmp_path):
    """SUMO 1.28 segfaults loading a grid without one of its connections (found by ``bench reliability``'s
    ``sumo_run``); libsumo would take pacer-plus down with it, so SUMO loads it in a child first."""
    import re

    from pacer_plus_core.reliability.sumo_files import seed_network
    from pacer_plus_core.sumo.network import SumoError, check_sumo_loads

    net = seed_network(tmp_path / "grid.net.xml")
    cfg_of = '<configuration><input><net-file value="{}"/></input></configuration>'.format
    (tmp_path / "ok.sumocfg").write_text(cfg_of("grid.net.xml"))
    check_sumo_loads(tmp_path / "ok.sumocfg")
    text = re.sub(r'<connection from="B1B0" to="B0A0" fromLane="1" toLane="1" via=":B0_0_0"[^>]*/>', "",
                  net.read_text(), count=1)  # fmt: skip
    assert text != net.read_text()
    (tmp_path / "bad.net.xml").write_text(text)
    cfg = tmp_path / "bad.sumocfg"
    cfg.write_text(cfg_of("bad.net.xml"))
    with pytest.raises(SumoError, match="SUMO could not load it"):
        check_sumo_loads(cfg)
    rc, _, err = _run([sys.executable, "-m", "pacer_plus_core.cli", "sumo", "--net", str(tmp_path / "bad.net.xml"),
                       "--cars", "0", "--pedestrians", "0", "--duration", "1", "--policy", "none", "--no-progress",
                       "--out", str(tmp_path / "out")])  # fmt: skip
    assert rc == 2 and "SUMO could not load it" in err and "Traceback" not in err, err[-800:]


def test_sumo_exiting_mid_run_ends_cleanly(town, tmp_path):
    rc, out, err = _script(f"""
        import json
        from pathlib import Path
        import pacer_plus_core.sumo.bridge as B
        step = B.SumoBridge.step
        def dying(self):
            if self.tick == 90:
                self.ls.close()  # SUMO goes away under the bridge
            step(self)
        B.SumoBridge.step = dying
        from pacer_plus_core.sumo.cosim import run_cosim
        s = run_cosim(B.BridgeConfig(Path({str(town)!r}), seed=42), 10.0, Path({str(tmp_path)!r}))
        print(json.dumps(s))
    """, tmp_path)  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out.strip().splitlines()[-1])
    assert s["errors"] >= 1 and "SUMO step failed" in s["error_messages"][0] and s["sim_seconds"] < 10
    with AnyReader([tmp_path / "bag"]) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    assert topics["/sumo/markers"] >= 80


@pytest.mark.parametrize("where, x, mode", [("crossing", 155.2, "physics"), ("jaywalking", 200.0, "physics"),
                                           ("crossing", 155.2, "kinematic")])  # fmt: skip
def test_cars_stop_for_a_pacer_plus_pedestrian(tmp_path, where, x, mode):
    """A car drives west to east through junction B1 on green; a pedestrian stands on the exit crossing
    (keepRoute 2) or on the car lane mid-block (keepRoute 6), and waves at it once it has stopped.

    The pedestrian's body is in the runtime (physics with the assisted ``cpu_v3`` policy, or
    kinematic); SUMO only sees where the bridge puts it. The car must stop before it and never reach
    it."""
    rc, out, err = _script(f"""
        import json
        from pathlib import Path
        import numpy as np
        from pacer_plus_core.sumo.bridge import BridgeConfig, ContentRule, SumoBridge
        from pacer_plus_core.sumo.town import make_town
        from pacer_plus_core.trajectory import Trajectory
        cfg = make_town(Path({str(tmp_path)!r}), cars=0, pedestrians=0)
        b = SumoBridge(BridgeConfig(cfg, physics_radius=0.0, content_rules=(ContentRule("wave_right", "right_arm"),)),
                       policy={str(POLICY)!r})
        b.add_pedestrian("hero", Trajectory.from_waypoints([[{x}, 148.4]]), ["B1C1"], mode={mode!r})
        b.ls.route.add("r0", ["A1B1", "B1C1", "C1D1"])
        b.ls.vehicle.add("car0", "r0", depart="now", departSpeed="max", departPos="20")
        n_links = len(b.ls.trafficlight.getRedYellowGreenState("B1"))
        xs, vs = [], []
        for k in range(20 * 30):
            if k % 3 == 0:
                b.ls.trafficlight.setRedYellowGreenState("B1", "G" * n_links)
            b.step()
            if "car0" in b.ls.vehicle.getIDList():
                xs.append(b.ls.vehicle.getPosition("car0")[0]); vs.append(b.ls.vehicle.getSpeed("car0"))
        hero = {{s.pid: s for s in b.sim.states()}}["sumo_hero"]
        assert hero.mode.value == {mode!r}
        print(json.dumps({{"max_front_x": max(xs), "min_speed": min(vs[30:]), "max_speed": max(vs),
                          "collisions": b.stats.collisions, "hero_xy": hero.pos[0, :2].tolist(),
                          "sumo_xy": list(b.ls.person.getPosition("hero")), "errors": b.stats.errors,
                          "waves": b.stats.content_events,
                          "arm_content": bool(b.sim.pedestrians["sumo_hero"].pool.content_mask[:, 23].any())}}))
        b.close()
    """, tmp_path)  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out.strip().splitlines()[-1])
    print(s)
    assert s["max_speed"] > 5.0  # it was driving
    assert s["min_speed"] < 0.1 and s["max_front_x"] < x - 1.0, s  # stopped before the pedestrian
    assert s["collisions"] == 0 and not s["errors"]
    assert s["waves"] == 1 and s["arm_content"]  # the content rule: wave at the car that stopped
    assert abs(s["sumo_xy"][0] - s["hero_xy"][0]) < 0.05 and abs(s["sumo_xy"][1] - s["hero_xy"][1]) < 0.05


def test_a_car_box_hits_a_body():
    """Vehicles are kinematic boxes in the physics pedestrians' worlds: driving one into a standing body
    is a contact, counted, and the body reacts (it is pushed)."""
    import numpy as np

    from pacer_plus_core.runtime import Simulation
    from pacer_plus_core.trajectory import Trajectory

    sim = Simulation("flat", policy=str(POLICY), vehicle_slots=2)
    sim.add("p", Trajectory.from_waypoints([[0.0, 0.0]]), mode="physics")
    xs = []
    for k in range(30):
        sim.set_vehicles([[-6.0 + 0.3 * k, 0.0, 0.0]])  # 9 m/s towards the pedestrian
        sim.step()
        xs.append(sim.states()[0].pos[0, 0])
    assert sim.vehicle_contacts >= 1  # onsets (a body can bounce off and be hit again)
    assert max(xs) - xs[0] > 0.5, np.round(xs, 2)  # pushed along the car's direction (before any recovery)
    sim.close()


def test_vehicle_boxes_take_each_vehicles_size():
    """A 12 m bus whose centre is 5.5 m away reaches a standing body; a 4.5 m car there does not; each
    pedestrian world sizes its boxes independently."""
    import numpy as np

    from pacer_plus_core.runtime import Simulation
    from pacer_plus_core.trajectory import Trajectory

    sim = Simulation("flat", policy=str(POLICY), vehicle_slots=1)
    sim.add("bus", Trajectory.from_waypoints([[0.0, 0.0]]), mode="physics")
    sim.add("car", Trajectory.from_waypoints([[0.0, 30.0]]), mode="physics")
    sim.step()
    sim.set_vehicles([[-5.5, 0.0, 0.0, 12.0, 2.5, 3.2], [-5.5, 30.0, 0.0, 4.5, 1.8, 1.4]])
    hit = {"bus": False, "car": False}
    for _ in range(6):
        sim.step()
        for pid, p in sim.pedestrians.items():
            hit[pid] |= p.vehicle_contact
    # vehicle_contacts counts contact onsets: the pushed body may part from the box and touch it again
    assert hit == {"bus": True, "car": False} and sim.vehicle_contacts >= 1
    models = {pid: p.model for pid, p in sim.pedestrians.items()}
    sizes = {k: m.geom_size[m.body_geomadr[m.body_mocapid >= 0][0]] for k, m in models.items()}
    np.testing.assert_allclose(sizes["bus"], [6.0, 1.25, 1.6])
    np.testing.assert_allclose(sizes["car"], [2.25, 0.9, 0.7])
    with pytest.raises(ValueError, match="positive sizes"):
        sim.set_vehicles([[0.0, 0.0, 0.0, -1.0, 2.0, 2.0]])
    sim.close()


@pytest.mark.parametrize("where, layer", [("corner", True), ("zebra", True), ("zebra", False)])
def test_zebra_crossing(tmp_path, where, layer):
    """An unsignalised zebra town. On the sidewalk at the zebra's corner a pedestrian gets keepRoute 3
    (a plan on its sidewalk edge) and does not hold the car up. On the zebra itself (keepRoute 2) the
    car stops for it thanks to the bridge's driver layer (``yield_to_bodies``); SUMO 1.28 alone
    drives through (the third case guards that finding). (The reference saw a free person at a zebra
    corner deadlock cars, sumo-coupling.md §1.3; here keepRoute 2 there did not, so the 3 is the
    reference's precaution.)"""
    rc, out, err = _script(f"""
        import json
        from pathlib import Path
        import numpy as np
        from pacer_plus_core.sumo.bridge import BridgeConfig, SumoBridge, keep_route
        from pacer_plus_core.sumo.town import make_town
        from pacer_plus_core.trajectory import Trajectory
        cfg = make_town(Path({str(tmp_path)!r}), cars=0, pedestrians=0, zebra=True)
        b = SumoBridge(BridgeConfig(cfg, physics_radius=0.0, yield_to_bodies={layer!r}))
        net = b.net
        side = np.array(net.getLane("B1C1_0").getShape())
        corner = side[0] + 1.0 * (side[1] - side[0]) / np.linalg.norm(side[1] - side[0])
        cross = np.array(net.getLane(":B1_c1_0").getShape()).mean(axis=0)
        mid = side[0] + 0.5 * (side[1] - side[0])
        krs = [keep_route(net, *p, b.zebras) for p in (corner, cross, mid)]
        xy = corner if {where!r} == "corner" else cross
        b.add_pedestrian("hero", Trajectory.from_waypoints([xy - b.offset]), ["B1C1"], mode="kinematic")
        b.ls.route.add("r0", ["A1B1", "B1C1", "C1D1"])
        b.ls.vehicle.add("car0", "r0", depart="now", departSpeed="max", departPos="20")
        xs, vs = [], []
        for k in range(25 * 30):
            b.step()
            if "car0" in b.ls.vehicle.getIDList():
                xs.append(b.ls.vehicle.getPosition("car0")[0]); vs.append(b.ls.vehicle.getSpeed("car0"))
        print(json.dumps({{"krs": krs, "zebras": len(b.zebras), "cross_x": float(cross[0]), "max_front_x": max(xs),
                          "min_speed": min(vs[30:]), "errors": b.stats.errors}}))
    """, tmp_path)  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out.strip().splitlines()[-1])
    assert s["zebras"] == 64 and not s["errors"], s
    assert s["krs"] == [3, 2, 2], s  # corner, on the zebra, mid-block sidewalk
    if where == "corner" or not layer:
        assert s["max_front_x"] > s["cross_x"] + 30.0, s  # drove on past the crossing
    else:
        assert s["min_speed"] < 0.1 and s["max_front_x"] < s["cross_x"] - 1.0, s  # stopped short of it


def test_focus_follows_an_ego_vehicle(town, tmp_path):
    """``focus_vehicle``: the level-of-detail focus is where that car is, as it drives."""
    rc, out, err = _script(f"""
        import json
        from pathlib import Path
        import numpy as np
        from pacer_plus_core.sumo.bridge import BridgeConfig, SumoBridge
        b = SumoBridge(BridgeConfig(Path({str(town)!r}), physics_radius=40.0, focus_vehicle="veh0", seed=42))
        start = b.focus.copy()
        gaps = []
        for k in range(10 * 30):
            b.step()
            if k % 3 == 2 and "veh0" in b.ls.vehicle.getIDList():
                gaps.append(float(np.linalg.norm(np.array(b.ls.vehicle.getPosition("veh0")) - b.offset - b.focus)))
        moved = float(np.linalg.norm(b.focus - start))
        print(json.dumps({{"moved": moved, "max_gap": max(gaps), "errors": b.stats.errors}}))
        b.close()
    """, tmp_path)  # fmt: skip
    assert rc == 0, err[-2000:]
    s = json.loads(out.strip().splitlines()[-1])
    assert s["moved"] > 20.0 and s["max_gap"] < 1e-6 and not s["errors"], s
