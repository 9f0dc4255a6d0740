"""SUMO scenarios from the pip ``eclipse-sumo`` tools: a grid town with sidewalks, crossings and lights.

``make_town`` runs ``netgenerate`` (grid, sidewalks guessed, crossings guessed, traffic lights at
every inner junction) and ``randomTrips.py`` twice (cars routed with duarouter through 6
intermediate waypoints so they stay in town; pedestrians walking at least 300 m), and writes a
``town.sumocfg`` with a 0.1 s step (3 control frames at 30 Hz). Recipe and numbers from
``shared/reference/sumo-coupling.md`` §4.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

STEP_LENGTH = 0.1
"""SUMO seconds per step: exactly 3 frames at 30 Hz (a 1/30 s step would be rounded to 33 ms)."""


def sumo_home() -> Path:
    """The pip wheel's SUMO_HOME."""
    import sumo

    return Path(sumo.SUMO_HOME)


def sumo_binary(name: str = "sumo") -> str:
    """Path of a SUMO executable from the wheel."""
    return str(sumo_home() / "bin" / name)


def _run(cmd: list[str], what: str, timeout: float = 300.0) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{what} did not finish within {timeout:.0f} s") from None
    if proc.returncode != 0:
        raise RuntimeError(f"{what} failed ({proc.returncode}): {(proc.stderr or proc.stdout).strip()[-800:]}")


def make_town(out: str | Path, grid: int = 4, block: float = 100.0, cars: int = 50, pedestrians: int = 50,
              seed: int = 42, zebra: bool = False) -> Path:  # fmt: skip
    """Write ``town.net.xml``, ``veh.rou.xml``, ``ped.rou.xml`` and ``town.sumocfg`` into ``out``.

    Args:
        out: folder (created).
        grid: junctions per side.
        block: block length (m).
        cars, pedestrians: how many of each depart within the first ``0.2 * n`` seconds.
        seed: randomTrips seed (cars use it, pedestrians ``seed + 1``).
        zebra: no traffic lights; every crossing is an unsignalised zebra crossing (pedestrians
            have priority; ``netconvert`` plain-XML round trip with ``priority="1"``).

    Returns:
        The ``.sumocfg`` path.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    net = out / "town.net.xml"
    lights = [] if zebra else ["--tls.guess", "--tls.guess.threshold", "40"]
    _run([sumo_binary("netgenerate"), "--grid", "--grid.number", str(grid), "--grid.length", str(block),
          "--grid.attach-length", str(block / 2), "--default.lanenumber", "1", "--default.speed", "13.89",
          "--sidewalks.guess", "--crossings.guess", "--default.sidewalk-width", "2.5", *lights,
          "--no-turnarounds", "true", "--offset.disable-normalization", "true",
          "--output-file", str(net)], "netgenerate")  # fmt: skip
    if zebra:
        _zebra_crossings(net)
    return write_scenario(net, out, cars, pedestrians, seed)


def _zebra_crossings(net: Path) -> None:
    """Rewrite ``net`` with every crossing ``priority="1"`` (plain-XML round trip through netconvert)."""
    import xml.etree.ElementTree as ET

    plain = net.parent / "plain"
    _run([sumo_binary("netconvert"), "-s", str(net), "--plain-output-prefix", str(plain)], "netconvert (plain)")
    con = Path(f"{plain}.con.xml")
    tree = ET.parse(con)
    for crossing in tree.getroot().iter("crossing"):
        crossing.set("priority", "1")
    tree.write(con)
    _run([sumo_binary("netconvert"), "-n", f"{plain}.nod.xml", "-e", f"{plain}.edg.xml", "-x", str(con),
          "--offset.disable-normalization", "true", "-o", str(net)], "netconvert (zebra)")  # fmt: skip


def write_scenario(net: str | Path, out: str | Path, cars: int = 50, pedestrians: int = 50, seed: int = 42) -> Path:
    """Random car and pedestrian trips on an existing network, and the ``town.sumocfg`` that runs them.

    Raises:
        RuntimeError: when a SUMO tool fails (its message is included), e.g. for a broken network.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    net = Path(net).resolve()
    if not net.is_file():
        raise FileNotFoundError(f"{net}: no such SUMO network")
    trips = str(sumo_home() / "tools" / "randomTrips.py")
    period = 0.2
    if cars:
        _run([sys.executable, trips, "-n", str(net), "-o", str(out / "veh.trips.xml"), "-r", str(out / "veh.rou.xml"),
              "-b", "0", "-e", f"{period * cars - 0.1:.1f}", "-p", str(period), "--seed", str(seed),
              "--fringe-factor", "5", "--intermediate", "6", "--prefix", "veh", "--validate",
              "--trip-attributes", 'departLane="best" departSpeed="max" departPos="random"'],
             "randomTrips (cars)")  # fmt: skip
    if pedestrians:
        # -r: randomTrips also writes a routed copy, by default to ./routes.rou.xml (the caller's folder)
        _run([sys.executable, trips, "-n", str(net), "-o", str(out / "ped.rou.xml"), "-r", str(out / "ped.routed.xml"),
              "-b", "0",
              "-e", f"{period * pedestrians - 0.1:.1f}", "-p", str(period), "--seed", str(seed + 1), "--pedestrians",
              "--min-distance", "300", "--prefix", "ped"], "randomTrips (pedestrians)")  # fmt: skip
    routes = ",".join(f for f, n in (("veh.rou.xml", cars), ("ped.rou.xml", pedestrians)) if n)
    cfg = out / "town.sumocfg"
    cfg.write_text(f"""<configuration>
  <input>
    <net-file value="{net}"/>
    {f'<route-files value="{routes}"/>' if routes else ''}
  </input>
  <time><step-length value="{STEP_LENGTH}"/></time>
  <processing>
    <time-to-teleport value="-1"/>
    <collision.check-junctions value="true"/>
    <collision.action value="warn"/>
    <pedestrian.model value="striping"/>
  </processing>
  <report><no-step-log value="true"/><no-warnings value="true"/></report>
</configuration>
""")
    return cfg
