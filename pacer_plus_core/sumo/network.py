"""SUMO network geometry for the bridge: the ground under it, zebra crossings, keepRoute, routes ahead."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacer_plus_core.terrain import Terrain, TerrainKind


class SumoError(RuntimeError):
    """SUMO failed (bad input files, SUMO exiting mid-run)."""


def flat_terrain_for(net) -> Terrain:
    """A flat terrain covering the network's bounding box (plus 10 m), 0.5 m cells."""
    (x0, y0), (x1, y1) = net.getBBoxXY()
    cell = 0.5
    nx, ny = int((x1 - x0 + 20) / cell) + 1, int((y1 - y0 + 20) / cell) + 1
    return Terrain(np.zeros((ny, nx)), cell, (x0 - 10.0, y0 - 10.0), np.ones((ny, nx), dtype=bool), TerrainKind.FLAT)


ZEBRA_NEAR = 3.0
"""A sidewalk or walking area this close (m) to an unsignalised zebra crossing gets keepRoute 3."""


def zebra_crossings(net) -> list:
    """The lanes of unsignalised crossings where pedestrians have priority (zebra crossings).

    A crossing at a junction without traffic lights whose pedestrian link is major (``M``).
    """
    out = []
    for edge in net.getEdges(withInternal=True):
        if edge.getFunction() != "crossing" or "traffic_light" in edge.getToNode().getType():
            continue
        states = [c.getState() for conns in edge.getIncoming().values() for c in conns]
        if "M" in states:
            out.extend(edge.getLanes())
    return out


def keep_route(net, x: float, y: float, zebras: list = ()) -> int:
    """``moveToXY``'s keepRoute for a pacer_plus pedestrian at (x, y) (sumo-coupling.md §7).

    On a crossing 2 (cars stop for it); on a car lane outside crossings (jaywalking) 6, so that
    cars see the person on their lane; on a sidewalk or walking area within ``ZEBRA_NEAR`` of an
    unsignalised zebra crossing (``zebras``, from ``zebra_crossings``) 3, keeping it on its
    route's edges (a free person standing at a zebra corner stops cars forever); everywhere else 2.

    (With SUMO 1.28, 2 crashed ``simulationStep`` when a body stepped back onto a walking area
    behind its current edge; the route-ahead bug that walked taken-over people backwards caused
    that, and after its fix 2 runs cleanly: ``tests/test_sumo.py``.)
    """
    best = None
    for lane, dist in net.getNeighboringLanes(x, y, 3.0, includeJunctions=True):
        if dist <= lane.getWidth() / 2 + 0.1 and (best is None or dist < best[1]):
            best = (lane, dist)
    if best is None:
        return 2
    lane = best[0]
    if lane.getEdge().getFunction() == "crossing":
        return 2
    if lane.allows("passenger") and not lane.allows("pedestrian"):
        return 6
    for z in zebras:
        if z.getClosestLanePosAndDist((x, y))[1] <= z.getWidth() / 2 + ZEBRA_NEAR:
            return 3
    return 2


def ahead_of(shape: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The vertices of polyline ``shape`` beyond the projection of ``p`` onto it (in shape order).

    Starting from the nearest *vertex* instead sent a person 3 m back to the start of its lane at
    take-over whenever the lane was a single segment.
    """
    seg = np.diff(shape, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    t = np.clip(np.einsum("ij,ij->i", p - shape[:-1], seg) / np.maximum(seg_len**2, 1e-12), 0.0, 1.0)
    d = np.linalg.norm(shape[:-1] + t[:, None] * seg - p, axis=1)
    k = int(np.argmin(d))
    along = cum[k] + t[k] * seg_len[k]
    return shape[cum > along + 0.05]


MAX_EXTENT_M = 20000.0
"""The largest network side the bridge takes (m): its ground is a height field over the whole box."""


def read_network(cfg: str | Path):
    """The ``sumolib`` network (with internal edges) that a ``.sumocfg`` names, checked.

    Raises:
        SumoError: one line naming the file and what is wrong: no configuration, no or a missing
            network file, not a readable network, no junctions, coordinates that are not finite, or
            a box over ``MAX_EXTENT_M`` on a side.
    """
    import sumolib

    cfg = Path(cfg)
    if not cfg.is_file():
        raise SumoError(f"{cfg}: no such SUMO configuration")
    net_file = net_file_of(cfg)
    try:
        net = sumolib.net.readNet(str(net_file), withInternal=True, withPedestrianConnections=True)
        nodes = np.array([n.getCoord()[:2] for n in net.getNodes()], dtype=np.float64).reshape(-1, 2)
        lanes = [lane for e in net.getEdges(withInternal=True) for lane in e.getLanes()]
        shapes = [np.array([pt[:2] for pt in lane.getShape()], dtype=np.float64).reshape(-1, 2) for lane in lanes]
        shapes += [np.array([pt[:2] for pt in n.getShape()], dtype=np.float64).reshape(-1, 2) for n in net.getNodes()]
        widths = np.array([lane.getWidth() for lane in lanes], dtype=np.float64)
        box = np.array(net.getBBoxXY(), dtype=np.float64).reshape(2, 2)
        offset = np.array(net.getLocationOffset(), dtype=np.float64).reshape(-1)
    except Exception as exc:  # sumolib raises plain exceptions (xml.sax errors, KeyError, IndexError, ...)
        raise SumoError(f"{net_file}: not a readable SUMO network ({type(exc).__name__}: "
                        f"{str(exc).splitlines()[0] if str(exc) else ''})") from None  # fmt: skip
    if not len(nodes):
        raise SumoError(f"{net_file}: the network has no junctions")
    if offset.shape[0] not in (2, 3):
        raise SumoError(f"{net_file}: netOffset must be 2 or 3 numbers, got {offset.shape[0]}")
    if not (np.isfinite(nodes).all() and np.isfinite(box).all() and np.isfinite(offset).all()
            and all(np.isfinite(sh).all() for sh in shapes)):  # fmt: skip
        raise SumoError(f"{net_file}: coordinates that are not finite numbers (junctions, shapes or netOffset)")
    if not (np.isfinite(widths).all() and (widths > 0).all() and (widths < 100).all()):
        raise SumoError(f"{net_file}: a lane width that is not a number in (0, 100) m")
    if (box[1] - box[0]).max() > MAX_EXTENT_M or np.abs(box).max() > 1e7:
        raise SumoError(f"{net_file}: the network spans more than {MAX_EXTENT_M:g} m (its box: {box.tolist()})")
    if any(len(sh) < 2 for sh in shapes[: len(lanes)]):
        raise SumoError(f"{net_file}: a lane whose shape has fewer than 2 points")
    return net


LOAD_CHECK_TIMEOUT_S = 120.0


def check_sumo_loads(cfg: str | Path) -> None:
    """Let SUMO load ``cfg`` in a child process first (``sumo -c cfg --end 0``).

    libsumo runs SUMO inside our process, and SUMO can crash on a damaged network (a segmentation
    fault on 1 of 20 mutated networks in ``bench reliability``'s ``sumo_run``): the child takes
    that crash instead, and the bridge reports it.

    Raises:
        SumoError: SUMO exited with an error or a signal, or took over ``LOAD_CHECK_TIMEOUT_S``.
    """
    import subprocess

    from pacer_plus_core.sumo.town import sumo_binary

    cmd = [sumo_binary(), "-c", str(cfg), "--end", "0", "--no-step-log", "true", "--no-warnings", "true"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=LOAD_CHECK_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise SumoError(f"{cfg}: SUMO took over {LOAD_CHECK_TIMEOUT_S:g} s to load it") from None
    if proc.returncode != 0:
        lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
        why = next((ln for ln in lines if ln.startswith("Error")), lines[-1] if lines else "no message")
        what = f"signal {-proc.returncode}" if proc.returncode < 0 else f"exit {proc.returncode}"
        raise SumoError(f"{cfg}: SUMO could not load it ({what}: {why[:200]})")


def net_file_of(cfg: Path) -> Path:
    """The network file a ``.sumocfg`` names (``SumoError`` when it is not valid XML, names none, or it is missing)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(cfg).getroot()
    except ET.ParseError as exc:
        raise SumoError(f"{cfg}: not valid XML ({exc})") from None
    node = root.find("./input/net-file")
    if node is None or not node.get("value"):
        raise SumoError(f"{cfg}: no <input><net-file value=.../> entry")
    path = (cfg.parent / node.get("value")).resolve()
    if not path.is_file():
        raise SumoError(f"{cfg}: network file {path} does not exist")
    return path
