"""Co-simulation with SUMO through libsumo: SUMO owns traffic, pacer_plus owns the bodies near the focus.

Clock: one SUMO step of 0.1 s = exactly 3 control frames at 30 Hz, counted with an integer tick.
Per SUMO step: push every pacer_plus-owned person with ``person.moveToXY`` (pelvis position, heading,
``keepRoute`` from ``keep_route``), ``simulationStep()``, mirror departed/arrived agents, read every
agent through subscriptions, then promote SUMO pedestrians near the focus to physics pedestrians
(their route ahead becomes the trajectory) and hand back those that leave the radius or reach the
end of that trajectory: a routable walk to their destination is appended *before* control is
released (otherwise SUMO fails with "Disconnected walk"). Between SUMO steps the SUMO agents are
interpolated across the 3 frames. libsumo is one simulation per process, driven from this thread
only (it holds the GIL while stepping). Facts from ``shared/reference/sumo-coupling.md``.

Ids: SUMO person ``ped12`` is runtime pedestrian ``sumo_ped12`` while pacer_plus owns it.
"""

from __future__ import annotations

import contextlib
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.runtime import Mode, Simulation
from pacer_plus_core.sumo.config import BridgeConfig, ContentRule, parse_focus
from pacer_plus_core.sumo.network import (
    SumoError,
    ahead_of,
    check_sumo_loads,
    flat_terrain_for,
    keep_route,
    read_network,
    zebra_crossings,
)
from pacer_plus_core.sumo.scene import terrain_from_network
from pacer_plus_core.sumo.town import STEP_LENGTH, sumo_binary
from pacer_plus_core.trajectory import Trajectory

log = logging.getLogger("pacer_plus.sumo")
FRAMES_PER_STEP = round(STEP_LENGTH * cv.CONTROL_HZ)
PREFIX = "sumo_"
MIN_WALK_S = 3.0
"""SUMO pedestrians are taken over only after walking this long in SUMO (see ``_ownership``)."""
MIN_LANE_POS = 1.5
"""... and at least this far (m) into (and from the end of) their current edge, so that a body that
sways back does not step behind the start of its edge (SUMO 1.28 crashed when keepRoute 2 put a
person onto the walking area behind its current edge; keepRoute 3 clamps it to the edge's start)."""


@dataclass
class Agent:
    """A SUMO agent as last read (and the read before, for interpolation)."""

    kind: str  # "vehicle" or "person"
    pos: np.ndarray
    angle: float
    prev_pos: np.ndarray
    prev_angle: float
    size: tuple[float, float, float] = (0.215, 0.5, 1.7)  # length, width, height (m)
    speed: float = 0.0


@dataclass
class Stats:
    """What the co-simulation reports."""

    sumo_steps: int = 0
    handovers_in: int = 0
    handovers_out: int = 0
    clean_handovers_out: int = 0
    collisions: int = 0
    errors: list[str] = field(default_factory=list)
    max_agents: int = 0
    max_physics: int = 0
    max_kinematic: int = 0
    mode_switches: int = 0
    content_events: int = 0
    position_errors: list[float] = field(default_factory=list)


class SumoBridge:
    """Runs SUMO and the pacer_plus ``Simulation`` together (see the module docstring)."""

    def __init__(self, cfg: BridgeConfig, policy=None, recorder=None) -> None:
        import libsumo

        self.cfg = cfg
        self.ls = libsumo
        self.recorder = recorder
        cfg_path = Path(cfg.sumocfg)
        self.net = read_network(cfg_path)
        self.offset = np.array(self.net.getLocationOffset(), dtype=np.float64)
        self.zebras = zebra_crossings(self.net)
        (x0, y0), (x1, y1) = self.net.getBBoxXY()
        centre = np.array(((x0 + x1) / 2, (y0 + y1) / 2))
        if cfg.focus is not None:
            self.focus = np.array(cfg.focus, dtype=np.float64)
        else:  # the junction nearest the network's centre: where pedestrians and cars meet
            nodes = np.array([n.getCoord()[:2] for n in self.net.getNodes()]) - self.offset
            self.focus = nodes[np.argmin(np.linalg.norm(nodes - centre, axis=1))]
        terrain = terrain_from_network(self.net) if cfg.scene == "network" else flat_terrain_for(self.net)
        self.sim = Simulation(terrain, policy=policy, vehicle_slots=cfg.vehicle_slots)
        self.agents: dict[str, Agent] = {}
        self.owned: dict[str, str] = {}  # SUMO person id -> runtime pedestrian id
        self.ends: dict[str, float] = {}  # SUMO person id -> trajectory end time
        self.departed: dict[str, float] = {}  # SUMO person id -> simulation time it departed
        self.pinned: set[str] = set()  # owned from the start (add_pedestrian): not subject to the radius
        self._rule_times: dict[tuple[str, int], float] = {}
        self._held: set[str] = set()  # vehicles the driver layer is slowing
        self.stats = Stats()
        self.tick = 0
        check_sumo_loads(cfg_path)  # a network that crashes SUMO crashes a child, not this process
        try:
            libsumo.start([sumo_binary(), "-c", str(cfg_path), "--step-length", str(STEP_LENGTH), "--seed",
                           str(cfg.seed), "--no-step-log", "true", "--no-warnings", "true"])  # fmt: skip
        except Exception as exc:  # libsumo raises TraCIException / FatalTraCIError
            raise SumoError(f"SUMO failed to start with {cfg_path}: {exc}") from None
        self.running = True

    # -- the loop -------------------------------------------------------------------------------
    def step(self) -> None:
        """One 30 Hz frame (a SUMO step every third frame)."""
        if self.tick % FRAMES_PER_STEP == 0:
            self._sumo_step()
        if self.cfg.vehicle_slots and self.owned:
            cars = [(*xy, yaw, *size) for kind, xy, yaw, size in self.agents_at().values() if kind == "vehicle"]
            self.sim.set_vehicles(np.array(cars).reshape(-1, 6))
        self.sim.step()
        self.tick += 1

    def _sumo_step(self) -> None:
        ls = self.ls
        states = {s.pid: s for s in self.sim.states()}
        pushed = {}
        try:
            for sid, rid in self.owned.items():
                s = states.get(rid)
                if s is None:
                    continue
                x, y = s.pos[0, :2] + self.offset
                yaw = float(rot.heading_angle(s.rot[0]))
                angle = (90.0 - math.degrees(yaw)) % 360.0
                ls.person.moveToXY(sid, "", float(x), float(y), angle, keep_route(self.net, x, y, self.zebras))
                pushed[sid] = np.array([x, y])
            ls.simulationStep()
        except Exception as exc:
            self._fail(f"SUMO step failed at t={self.sim.time:.1f} s: {exc}")
            return
        self.stats.sumo_steps += 1
        self.stats.collisions += len(ls.simulation.getCollisions())
        for vid in ls.simulation.getDepartedIDList():
            ls.vehicle.subscribe(vid, [0x42, 0x43, 0x40])  # POSITION, ANGLE, SPEED
            size = (ls.vehicle.getLength(vid), ls.vehicle.getWidth(vid), ls.vehicle.getHeight(vid))
            self.agents[vid] = Agent("vehicle", np.zeros(2), 0.0, np.zeros(2), 0.0, size)
        for pid in ls.simulation.getDepartedPersonIDList():
            ls.person.subscribe(pid, [0x42, 0x43])
            self.agents[pid] = Agent("person", np.zeros(2), 0.0, np.zeros(2), 0.0)
            self.departed[pid] = self.sim.time
        for gone in list(ls.simulation.getArrivedIDList()) + list(ls.simulation.getArrivedPersonIDList()):
            self.agents.pop(gone, None)
            self._release(gone)
        for domain in (ls.vehicle, ls.person):
            for aid, res in domain.getAllSubscriptionResults().items():
                a = self.agents.get(aid)
                if a is None or 0x42 not in res:
                    continue
                first = not a.pos.any()
                a.prev_pos, a.prev_angle = (a.pos, a.angle) if not first else (np.array(res[0x42][:2]), res[0x43])
                a.pos, a.angle = np.array(res[0x42][:2], dtype=np.float64), float(res[0x43])
                a.speed = float(res.get(0x40, 0.0))
        for sid, xy in pushed.items():  # where SUMO put each body versus where it is
            a = self.agents.get(sid)
            if a is not None:
                self.stats.position_errors.append(float(np.linalg.norm(a.pos - xy)))
        self.stats.max_agents = max(self.stats.max_agents, len(self.agents))
        ego = self.agents.get(self.cfg.focus_vehicle) if self.cfg.focus_vehicle else None
        if ego is not None and ego.pos.any():
            self.focus = ego.pos - self.offset
        self._ownership()
        if self.cfg.yield_to_bodies:
            self._yield_to_bodies(pushed)
        if self.cfg.content_rules and self.owned:
            self._apply_rules(states)

    def _yield_to_bodies(self, bodies: dict[str, np.ndarray]) -> None:
        """The driver layer (``BridgeConfig.yield_to_bodies``): brake for pacer_plus bodies ahead."""
        ls = self.ls
        pts = np.array(list(bodies.values())).reshape(-1, 2)  # SUMO frame (offset applied)
        decel = 4.5  # m/s^2, SUMO's default passenger-car deceleration
        for vid, a in self.agents.items():
            if a.kind != "vehicle" or not a.pos.any():
                continue
            need = None
            if len(pts):
                yaw = math.radians(90.0 - a.angle)
                fwd = np.array([math.cos(yaw), math.sin(yaw)])
                rel = pts - a.pos  # from the front bumper
                ahead = rel @ fwd
                lateral = np.abs(rel @ np.array([-fwd[1], fwd[0]]))
                reach = a.speed**2 / (2 * decel) + 6.0
                block = (ahead > -0.5) & (ahead < reach) & (lateral < a.size[1] / 2 + 1.0)
                if block.any():
                    need = math.sqrt(2 * decel * max(float(ahead[block].min()) - 2.0, 0.0))
            try:
                if need is not None:
                    ls.vehicle.setSpeed(vid, min(need, a.speed))
                    self._held.add(vid)
                elif vid in self._held:
                    ls.vehicle.setSpeed(vid, -1)  # back to SUMO's car-following
                    self._held.discard(vid)
            except Exception:  # the vehicle left SUMO this step
                self._held.discard(vid)

    def _apply_rules(self, states: dict) -> None:
        """Content rules for the pacer_plus pedestrians (``states``: this SUMO step's, by runtime id)."""
        stopped = np.array([a.pos - self.offset for a in self.agents.values()
                            if a.kind == "vehicle" and a.speed < 0.3]).reshape(-1, 2)  # fmt: skip
        if not len(stopped):
            return
        for sid, rid in self.owned.items():
            s = states.get(rid)
            if s is None:
                continue
            for k, rule in enumerate(self.cfg.content_rules):
                last = self._rule_times.get((sid, k), -math.inf)
                if self.sim.time - last < rule.cooldown:
                    continue
                near = np.min(np.linalg.norm(stopped - s.pos[0, :2], axis=1))
                if rule.when == "vehicle_stopped" and near < rule.distance:
                    self.sim.update(rid, content=rule.content, parts=rule.parts)
                    self._rule_times[(sid, k)] = self.sim.time
                    self.stats.content_events += 1
                    log.info("%s: %s (a car stopped nearby)", rid, rule.content)

    def _ownership(self) -> None:
        """Level of detail around the focus.

        Within ``physics_radius`` (at most ``max_physics``): physics pedestrians; within
        ``kinematic_radius``: full-body kinematic pedestrians (planner playback), also driven by
        pacer_plus; beyond 1.2 × ``kinematic_radius``: handed back to SUMO (simple markers). Crossing
        the inner radius switches the mode in place (the runtime's seamless switch). At the end of
        its planned stretch a pedestrian gets the next stretch of its SUMO route.
        """
        ls = self.ls
        r_phys = self.cfg.physics_radius
        r_kin = max(self.cfg.kinematic_radius, r_phys)
        dist = {sid: float(np.linalg.norm(a.pos - self.offset - self.focus)) for sid, a in self.agents.items()}
        physics = {sid for sid, rid in self.owned.items() if self.sim.mode_of(rid) is Mode.PHYSICS}
        for sid, rid in list(self.owned.items()):
            if sid in self.pinned:
                continue
            if (sid not in dist or dist[sid] > 1.2 * r_kin) and self._hand_back(sid):
                physics.discard(sid)
                continue
            if self.sim.time >= self.ends[sid]:
                traj = self._route_ahead(sid, self.agents[sid])
                if traj is None and self._hand_back(sid):
                    physics.discard(sid)
                    continue
                if traj is None:  # still on a junction: try again in a second
                    self.ends[sid] = self.sim.time + 1.0
                else:
                    self.sim.update(rid, trajectory=traj)
                    self.ends[sid] = self.sim.time + float(traj.times[-1])
            if sid in physics and dist[sid] > 1.2 * r_phys:
                self.sim.update(rid, mode=Mode.KINEMATIC)
                physics.discard(sid)
                self.stats.mode_switches += 1
            elif sid not in physics and dist[sid] <= r_phys and len(physics) < self.cfg.max_physics:
                self.sim.update(rid, mode=Mode.PHYSICS)
                physics.add(sid)
                self.stats.mode_switches += 1
        for sid, a in list(self.agents.items()):
            if a.kind != "person" or sid in self.owned or dist.get(sid, math.inf) > r_kin:
                continue
            if self.sim.time - self.departed.get(sid, self.sim.time) < MIN_WALK_S:
                continue  # moving a person SUMO has just inserted crashed SUMO 1.28 (segfault)
            road = ls.person.getRoadID(sid)
            if not road or road.startswith(":"):
                continue  # take over on sidewalks only, not mid-junction
            if not MIN_LANE_POS <= ls.person.getLanePosition(sid) <= self.net.getEdge(road).getLength() - MIN_LANE_POS:
                continue
            traj = self._route_ahead(sid, a)
            if traj is None:
                continue
            mode = Mode.PHYSICS if dist[sid] <= r_phys and len(physics) < self.cfg.max_physics else Mode.KINEMATIC
            rid = PREFIX + sid
            self.sim.add(rid, traj, mode=mode)
            if mode is Mode.PHYSICS:
                physics.add(sid)
            self.owned[sid] = rid
            self.ends[sid] = self.sim.time + float(traj.times[-1])
            self.stats.handovers_in += 1
        self.stats.max_physics = max(self.stats.max_physics, len(physics))
        self.stats.max_kinematic = max(self.stats.max_kinematic, len(self.owned) - len(physics))

    def _route_ahead(self, sid: str, a: Agent) -> Trajectory | None:
        """The next ``lookahead`` metres of a SUMO person's walk, on its sidewalk lanes, local frame."""
        ls = self.ls
        edges = list(ls.person.getEdges(sid))
        road = ls.person.getRoadID(sid)
        if road.startswith(":"):  # on a crossing or walking area: continue onto the next sidewalk
            road = ls.person.getNextEdge(sid)
        if road not in edges:
            return None
        pts = [a.pos.copy()]
        for eid in edges[edges.index(road) :]:
            edge = self.net.getEdge(eid)
            lane = next((ln for ln in edge.getLanes() if ln.allows("pedestrian")), None)
            if lane is None:
                continue
            shape = np.array(lane.getShape(), dtype=np.float64)
            if np.linalg.norm(shape[-1] - pts[-1]) < np.linalg.norm(shape[0] - pts[-1]):
                shape = shape[::-1]  # walking against the edge direction
            if eid == road:  # only the part of its lane ahead of the person
                shape = ahead_of(shape, pts[0])
            pts.extend(shape)
            length = np.sum(np.linalg.norm(np.diff(np.array(pts), axis=0), axis=1))
            if length >= self.cfg.lookahead:
                break
        pts = np.array(pts) - self.offset
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 0.05])
        pts = pts[keep]
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if cum[-1] > self.cfg.lookahead:  # cut the polyline at the lookahead distance
            k = int(np.searchsorted(cum, self.cfg.lookahead))
            w = (self.cfg.lookahead - cum[k - 1]) / (cum[k] - cum[k - 1])
            pts = np.vstack([pts[:k], (1 - w) * pts[k - 1] + w * pts[k]])
        if len(pts) < 2:
            return None
        speed = float(np.clip(ls.person.getMaxSpeed(sid), 0.5, 1.8))
        return Trajectory.from_waypoints(pts, speed=speed, start_time=0.0)

    def add_pedestrian(self, sid: str, trajectory: Trajectory, plan_edges: list[str] | None = None,
                       rid: str | None = None, **kwargs) -> str:  # fmt: skip
        """Add a pedestrian that pacer_plus owns from the start (a SUMO person ``sid`` mirrors it).

        Args:
            sid: the SUMO person id.
            trajectory: its path (world frame).
            plan_edges: the SUMO walk it is given (its first edge is where it is added); keepRoute
                keeps it on these edges. Default: SUMO's pedestrian route between the sidewalks
                nearest the trajectory's first and last points.
            rid: the runtime id (default ``sumo_<sid>``).
            kwargs: passed to ``Simulation.add`` (body, content, mode, ...).

        Returns:
            The runtime id. The SUMO person exists after the next SUMO step.

        Raises:
            SumoError: when SUMO cannot place or route it (the pedestrian is not added).
        """
        ls = self.ls
        try:
            if plan_edges is None:
                ends = []
                for x, y in (trajectory.points[0], trajectory.points[-1]):
                    edge, _, _ = ls.simulation.convertRoad(float(x + self.offset[0]), float(y + self.offset[1]),
                                                           False, "pedestrian")  # fmt: skip
                    ends.append(edge)
                route = ls.simulation.findIntermodalRoute(ends[0], ends[1]) if ends[0] != ends[1] else []
                plan_edges = [e for stage in route for e in stage.edges] or [ends[0]]
            ls.person.add(sid, plan_edges[0], 0.0, depart=-3)
            ls.person.appendWalkingStage(sid, plan_edges, 0.5 * self.net.getEdge(plan_edges[-1]).getLength())
        except Exception as exc:  # libsumo's TraCIException
            raise SumoError(f"SUMO cannot add pedestrian {sid!r}: {exc}") from None
        rid = rid or PREFIX + sid
        self.sim.add(rid, trajectory, **kwargs)
        self.owned[sid] = rid
        self.ends[sid] = math.inf
        self.pinned.add(sid)
        return rid

    def remove_pedestrian(self, rid: str) -> None:
        """Remove a pacer_plus pedestrian and its SUMO person (either may already be gone)."""
        sid = next((k for k, v in self.owned.items() if v == rid), None)
        if sid is None:
            if rid in self.sim.pedestrians:
                self.sim.remove(rid)
            return
        self._release(sid)
        with contextlib.suppress(Exception):
            self.ls.person.remove(sid)

    def _release(self, sid: str) -> None:
        """Stop driving SUMO person ``sid``: its body leaves the runtime and the ownership tables."""
        rid = self.owned.pop(sid, None)
        if rid is not None and rid in self.sim.pedestrians:
            self.sim.remove(rid)
        self.ends.pop(sid, None)
        self.pinned.discard(sid)

    def _hand_back(self, sid: str) -> bool:
        """Give a pedestrian back to SUMO with a routable walk to its destination, then release it.

        Returns False (and keeps it) while the person is on a junction's internal edge (crossing or
        walking area), where no walk can start; it is handed back once it reaches a sidewalk.
        """
        ls = self.ls
        if sid in self.agents:
            with contextlib.suppress(Exception):
                if ls.person.getRoadID(sid).startswith(":"):
                    return False
        self._release(sid)
        self.stats.handovers_out += 1
        try:
            cur = ls.person.getRoadID(sid)
            if cur.startswith(":"):
                cur = ls.person.getNextEdge(sid) or cur
            edges = list(ls.person.getEdges(sid))
            goal = edges[-1] if edges else cur
            if cur.startswith(":") or not goal:
                raise SumoError(f"no edge to route {sid} from")
            route = ls.simulation.findIntermodalRoute(cur, goal)
            walk = [e for stage in route for e in stage.edges] or [cur]
            ls.person.appendWalkingStage(sid, walk, 0.5 * self.net.getEdge(walk[-1]).getLength())
            ls.person.removeStage(sid, 0)
            self.stats.clean_handovers_out += 1
        except Exception as exc:  # a person SUMO cannot route: take it out rather than break SUMO
            log.warning("hand-back of %s failed (%s): removed from SUMO", sid, exc)
            self.stats.errors.append(f"hand-back of {sid}: {exc}")
            with contextlib.suppress(Exception):
                ls.person.remove(sid)
            self.agents.pop(sid, None)
        return True

    def _fail(self, text: str) -> None:
        log.error(text)
        self.stats.errors.append(text)
        self.running = False

    # -- reading out ----------------------------------------------------------------------------
    def agents_at(self) -> dict[str, tuple[str, np.ndarray, float, tuple[float, float, float]]]:
        """SUMO-owned agents now, interpolated across the 3 frames.

        Returns ``{id: (kind, centre xy, yaw, (length, width, height))}``; sizes from the SUMO vType.

        Vehicles: SUMO gives the front-bumper centre; the centre is half a length behind it.
        """
        alpha = (self.tick % FRAMES_PER_STEP) / FRAMES_PER_STEP
        out = {}
        for aid, a in self.agents.items():
            if aid in self.owned:
                continue
            xy = (1 - alpha) * a.prev_pos + alpha * a.pos - self.offset
            d = (a.angle - a.prev_angle + 180.0) % 360.0 - 180.0
            yaw = math.radians(90.0 - (a.prev_angle + alpha * d))
            if a.kind == "vehicle":
                xy = xy - 0.5 * a.size[0] * np.array([math.cos(yaw), math.sin(yaw)])
            out[aid] = (a.kind, xy, yaw, a.size)
        return out

    def close(self) -> None:
        """Close SUMO (safe to call twice) and the simulation."""
        if self.running or getattr(self, "ls", None) is not None:
            with contextlib.suppress(Exception):
                self.ls.close()
            self.running = False
        self.sim.close()


__all__ = ["BridgeConfig", "ContentRule", "SumoBridge", "SumoError", "keep_route", "parse_focus"]
