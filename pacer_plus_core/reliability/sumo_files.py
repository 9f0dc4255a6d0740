"""SUMO networks and ``.sumocfg`` files as input channels.

A small generated town (``netgenerate``: a 2 × 2 grid with sidewalks and crossings) is the seed.
``sumo_network`` mutates the network (an attribute set to a hostile value, an element dropped,
truncation, flipped bytes, random bytes) and ``sumo_config`` the configuration that names it; both
go through what the bridge does with them before SUMO starts (``sumo.network.read_network``, the
ground under the network, its zebra crossings). ``sumo_run`` takes a mutated network through
``pacer-plus sumo --net`` in a child process (randomTrips, SUMO itself, one second of
co-simulation): exit 0, or exit 2 with one error line; anything else (a traceback, a signal, a hang)
is a crash.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

HOSTILE = ("nan", "inf", "-inf", "1e12", "-1", "0", "", "abc", "1,2", "0,0 nan,1", "0,0", "1e400", "-0", "&amp;",
           "99999999999999999999")  # fmt: skip
ATTRIBUTES = ("x", "y", "shape", "length", "width", "convBoundary", "netOffset", "origBoundary", "id", "from", "to",
              "speed", "index", "type", "incLanes", "intLanes", "allow", "disallow", "function", "state", "dir",
              "fromLane", "toLane", "via", "tl", "linkIndex", "priority", "numLanes", "crossingEdges")  # fmt: skip
RUN_TIMEOUT_S = 120.0


class SumoInputError(ValueError):
    """A SUMO input the product rejected (its one-line message)."""


def _mutate_xml(text: str, rng: np.random.Generator) -> bytes:
    """A network's XML with one of: attributes set to hostile values, an element dropped, truncation, bytes."""
    k = rng.integers(10)
    if k < 5:  # one to three attributes set to hostile (or merely different) values
        for _ in range(int(rng.integers(1, 4))):
            name = str(rng.choice(ATTRIBUTES))
            hits = [m.span(1) for m in re.finditer(rf'\b{name}="([^"]*)"', text)]
            if hits:
                a, b = hits[int(rng.integers(len(hits)))]
                text = text[:a] + str(rng.choice(HOSTILE)) + text[b:]
        return text.encode()
    if k < 7:  # an element dropped
        spans = [m.span() for m in re.finditer(r"<(edge|lane|junction|connection|request|tlLogic)\b[^>]*?/>", text)]
        if spans:
            a, b = spans[int(rng.integers(len(spans)))]
            text = text[:a] + text[b:]
        return text.encode()
    blob = bytearray(text.encode())
    if k == 7:
        return bytes(blob[: rng.integers(len(blob))])
    if k == 8:
        for i in rng.integers(0, len(blob), rng.integers(1, 8)):
            blob[i] = int(rng.integers(256))
        return bytes(blob)
    return bytes(rng.integers(0, 256, rng.integers(0, 2000), dtype=np.uint8))


def seed_network(path: Path) -> Path:
    """Write the seed network (a 2 × 2 grid of 30 m blocks, sidewalks and crossings) to ``path``."""
    from pacer_plus_core.sumo.town import sumo_binary

    subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", "2", "--grid.length", "30",
                    "--default.lanenumber", "1", "--sidewalks.guess", "--crossings.guess", "--no-turnarounds", "true",
                    "--output-file", str(path)], check=True, capture_output=True, timeout=60)  # fmt: skip
    return path


def _config(net: str) -> str:
    return f'<configuration>\n  <input>\n    <net-file value="{net}"/>\n  </input>\n</configuration>\n'


def sumo_channels(work: Path) -> list[tuple]:
    """``(name, make, parse, errors, valid[, share, hang_s])`` of the SUMO channels (empty without SUMO's tools)."""
    try:
        from pacer_plus_core.sumo.network import SumoError, flat_terrain_for, read_network, zebra_crossings
        from pacer_plus_core.sumo.scene import terrain_from_network
    except ImportError:  # sumolib / eclipse-sumo not installed
        return []
    work.mkdir(parents=True, exist_ok=True)
    seed_text = seed_network(work / "seed.net.xml").read_text()

    def through_bridge(cfg: Path):
        try:
            net = read_network(cfg)
            return flat_terrain_for(net), terrain_from_network(net), zebra_crossings(net)
        except SumoError as exc:
            raise SumoInputError(str(exc)) from None

    def valid(v) -> bool:
        flat, ground, _ = v
        return bool(np.isfinite(ground.heights).all() and np.isfinite(ground.origin).all() and flat.heights.size)

    def parse_network(blob: bytes):
        (work / "net.net.xml").write_bytes(blob)
        (work / "net.sumocfg").write_text(_config("net.net.xml"))
        return through_bridge(work / "net.sumocfg")

    def make_config(rng):
        text = _config(str(rng.choice(["seed.net.xml", "seed.net.xml", "missing.net.xml", "", str(work)])))
        if rng.random() < 0.6:
            return _mutate_xml(text, rng) if rng.random() < 0.5 else bytes(
                rng.integers(0, 256, rng.integers(0, 200), dtype=np.uint8))
        return text.encode()

    def parse_config(blob: bytes):
        (work / "cfg.sumocfg").write_bytes(blob)
        return through_bridge(work / "cfg.sumocfg")

    def run(blob: bytes):
        net = work / "run.net.xml"
        net.write_bytes(blob)
        cmd = [sys.executable, "-m", "pacer_plus_core.cli", "sumo", "--net", str(net), "--cars", "2",
               "--pedestrians", "2", "--duration", "1", "--policy", "none", "--no-progress", "--out", str(work / "run")]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise RuntimeError(f"pacer-plus sumo took over {RUN_TIMEOUT_S:g} s") from None
        lines = [ln for ln in proc.stderr.strip().splitlines() if "error" in ln.lower()]
        if proc.returncode == 0:
            return proc.returncode
        if proc.returncode == 2 and lines and "Traceback" not in proc.stderr:
            raise SumoInputError("\n".join(lines[-1:]))
        raise RuntimeError(f"exit {proc.returncode}: {proc.stderr.strip()[-300:]!r}")

    def make_network(rng):
        return _mutate_xml(seed_text, rng) if rng.random() < 0.9 else seed_text.encode()

    return [("sumo_network", make_network, parse_network, (SumoInputError,), valid),
            ("sumo_config", make_config, parse_config, (SumoInputError,), valid),
            ("sumo_run", make_network, run, (SumoInputError,), lambda rc: rc == 0, 0.002, RUN_TIMEOUT_S)]  # fmt: skip
