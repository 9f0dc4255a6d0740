"""Scale-out past one process: a street's pedestrians split over several runtime processes.

``ShardedSimulation`` looks like a ``Simulation`` to ``session.run_session`` (``add_many``, ``step``,
``states``, ``remove``, ``pedestrians``, ``mode_of``, ``model_of``, ``assist_figures``, ``timing``,
``falls``, ``close``), but each pedestrian lives in one of ``processes`` forked worker processes,
each a ``Simulation`` of its share (pedestrian ``i`` of ``add_many`` goes to process ``i % processes``).
Every frame the workers step at once and send their states back; the caller records them as it
would one ``Simulation``'s (one bag, one encoder: the same topics and messages). Pedestrians do not
collide with each other in either form, so a shard needs nothing from the others.

What a process buys: a ``Simulation`` runs its physics in threads (MuJoCo releases the GIL), but
its observations, inference and bookkeeping are Python under one GIL; each process has its own.
Forked, so the workers inherit the loaded policy (with any assist override), the modules and the
motion database; each runs one BLAS (and, where loaded, torch) thread. Deterministic for a seed
and a process count.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import pickle
import signal
import sys
import traceback
from dataclasses import dataclass, field

from pacer_plus_core import conventions as cv
from pacer_plus_core.env.control import AssistTally
from pacer_plus_core.humanoid.body import BodyParams
from pacer_plus_core.runtime.pedestrian import Mode, StateBatch
from pacer_plus_core.runtime.simulation import Simulation, assist_summary, env_config
from pacer_plus_core.runtime.worlds import Worlds
from pacer_plus_core.terrain import Terrain
from pacer_plus_core.trajectory import Trajectory

log = logging.getLogger("pacer_plus.runtime")

REPLY_TIMEOUT_S = 600.0
"""A worker that has not answered a request in this long is taken for dead (the run stops with an error)."""


@dataclass
class ShardPedestrian:
    """What the caller of a ``ShardedSimulation`` sees of a pedestrian (its worker has the rest)."""

    pid: str
    body: BodyParams
    trajectory: Trajectory
    mode: Mode
    falls: int = 0
    warnings: list[str] = field(default_factory=list)


def _worker(conn, terrain: Terrain, policy, seed: int, threads: int) -> None:
    """One shard: a ``Simulation`` driven by requests on ``conn`` until ``close``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's: it ends the run and stops the workers
    if "torch" in sys.modules:  # the processes are the parallelism (the runtime's own inference is numpy)
        sys.modules["torch"].set_num_threads(1)
    sim = Simulation(terrain, policy=policy, threads=threads, seed=seed)
    try:
        while True:
            op, arg = conn.recv()
            try:
                if op == "add_many":
                    sim.add_many(arg, processes=1)  # the shards already plan side by side
                    reply = {pid: (p.body, p.trajectory, sim.mode_of(pid)) for pid, p in sim.pedestrians.items()}
                elif op == "remove":
                    for pid in arg:
                        sim.remove(pid)
                    reply = None
                elif op == "step":
                    for pid in arg:
                        sim.remove(pid)
                    sim.step()
                    reply = (sim.states(), sim.falls)
                elif op == "figures":
                    reply = (sim.assist_tally, sim.assist_releases, dict(sim.timing))
                elif op == "close":
                    conn.send(("ok", None))
                    return
                else:
                    raise ValueError(f"unknown request {op!r}")
                conn.send(("ok", reply))
            except Exception as exc:  # the caller raises it (the worker's traceback at debug level)
                log.debug("runtime process: %s", traceback.format_exc())
                try:
                    conn.send(("error", exc))
                except (TypeError, AttributeError, pickle.PicklingError):  # an exception that does not pickle
                    conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
    finally:
        sim.close()
        conn.close()


class ShardedSimulation:
    """Pedestrians on one terrain in ``processes`` runtime processes, stepped together (module docstring).

    Args:
        terrain: the ground.
        policy: a ``Policy`` for physics mode (each worker inherits it), or None.
        processes: worker processes (at least 1).
        threads: physics threads in each worker (1: the processes share the cores).
        seed: every worker's ``Simulation`` seed.
    """

    def __init__(self, terrain: Terrain, policy=None, processes: int = 2, threads: int = 1, seed: int = 0) -> None:
        if processes < 1:
            raise ValueError(f"processes must be >= 1, got {processes!r}")
        self.terrain, self.policy = terrain, policy
        self.tick = 0
        self.pedestrians: dict[str, ShardPedestrian] = {}
        self.falls = 0
        self.timing: dict[str, float] = {}
        self._owner: dict[str, int] = {}
        self._removed: list[list[str]] = [[] for _ in range(processes)]
        self._states = StateBatch.empty()
        self._worlds: Worlds | None = None  # models for rendering, built here on demand
        self._figures: dict | None = None  # the assist figures, kept when the processes stop
        from pacer_plus_core.planner.database import default_database

        default_database()  # built once here, before the fork: every worker inherits it
        ctx = multiprocessing.get_context("fork")
        self._conns, self._procs = [], []
        for _ in range(processes):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, terrain, policy, seed, threads), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)

    @property
    def processes(self) -> int:
        """Worker processes."""
        return len(self._conns)

    @property
    def time(self) -> float:
        """Simulation time (s)."""
        return self.tick / cv.CONTROL_HZ

    def _ask(self, shards, op: str, args) -> list:
        """Send ``(op, arg)`` to each of ``shards`` (all sent before any reply is read); their replies.

        Every reply is read before a worker's error is raised (here, as the worker raised it), so the
        next request gets its own replies.
        """
        shards = list(shards)
        for k, arg in zip(shards, args, strict=True):
            self._conns[k].send((op, arg))
        replies, error = [], None
        for k in shards:
            conn = self._conns[k]
            if not conn.poll(REPLY_TIMEOUT_S):
                raise RuntimeError(f"runtime process {k} did not answer {op!r} in {REPLY_TIMEOUT_S:.0f} s")
            try:
                status, value = conn.recv()
            except EOFError:
                raise RuntimeError(f"runtime process {k} ended (exit code {self._procs[k].exitcode})") from None
            if status != "ok" and error is None:
                error = value
            replies.append(value)
        if error is not None:
            raise error
        return replies

    def add_many(self, entries: list[dict]) -> None:
        """Add pedestrians (``Simulation.add``'s keywords each); entry ``i`` goes to process ``i % processes``.

        All or none: when one is refused (``Simulation.add``'s errors, raised here), none is added.
        """
        n = self.processes
        shares = [[e for i, e in enumerate(entries) if i % n == k] for k in range(n)]
        try:
            added = self._ask(range(n), "add_many", shares)
        except (ValueError, TypeError):
            self._ask(range(n), "remove", [[str(e.get("pid")) for e in share] for share in shares])
            raise
        for k, (share, known) in enumerate(zip(shares, added, strict=True)):
            for e in share:
                pid = str(e["pid"])
                self.pedestrians[pid] = ShardPedestrian(pid, *known[pid])
                self._owner[pid] = k

    def remove(self, pid: str) -> None:
        """Drop a pedestrian before the next step (unknown ids are ignored)."""
        pid = str(pid)
        k = self._owner.pop(pid, None)
        if k is not None:
            self._removed[k].append(pid)
            self.pedestrians.pop(pid)

    def step(self) -> None:
        """Advance every process by one control frame."""
        n = self.processes
        removed, self._removed = self._removed, [[] for _ in range(n)]
        replies = self._ask(range(n), "step", removed)
        states = StateBatch.join([shard_states for shard_states, _ in replies])
        for pid, flags, warnings in zip(states.pids, states.flags, states.warnings, strict=True):
            p = self.pedestrians.get(pid)
            if p is not None:
                p.falls, p.warnings = flags[2], list(warnings)
        self.falls = sum(shard_falls for _, shard_falls in replies)
        self._states = states
        self.tick += 1

    def states(self) -> StateBatch:
        """Every active pedestrian's state after the last step, process by process."""
        return self._states

    def mode_of(self, pid: str) -> Mode:
        """The mode a pedestrian is animated in (its worker's ``mode_of`` at the add: shards have no ``update``)."""
        return self.pedestrians[str(pid)].mode

    def model_of(self, pid: str):
        """The MuJoCo scene model of a pedestrian's body (built in this process, for rendering)."""
        if self._worlds is None:
            self._worlds = Worlds(self.terrain, env_config(self.policy).physics, 0, 1)
        return self._worlds.model(self.pedestrians[str(pid)].body)[0]

    def assist_figures(self) -> dict:
        """``Simulation.assist_figures`` over every process's pedestrian-frames (also refreshes ``timing``).

        After ``close``: the figures as they were when the processes stopped.
        """
        if not self._conns:
            return dict(self._figures or {})
        tally = AssistTally()
        releases = 0
        timing: dict[str, float] = {}
        for shard_tally, shard_releases, shard_timing in self._ask(range(self.processes), "figures",
                                                                   [None] * self.processes):  # fmt: skip
            tally.merge(shard_tally)
            releases += shard_releases
            for stage, s in shard_timing.items():  # seconds summed over the processes (they ran side by side)
                timing[stage] = timing.get(stage, 0.0) + s
        self.timing = timing
        self._figures = assist_summary(tally, releases, self.policy)
        return dict(self._figures)

    def close(self) -> None:
        """Stop the worker processes, keeping their assist figures and timing (safe to call twice)."""
        if self._conns and all(proc.is_alive() for proc in self._procs):
            with contextlib.suppress(RuntimeError):  # a worker failed: its figures are lost, the others still stop
                self.assist_figures()
        for conn, proc in zip(self._conns, self._procs, strict=True):
            if proc.is_alive():
                try:
                    conn.send(("close", None))
                    if conn.poll(10.0):
                        conn.recv()
                except (OSError, EOFError):
                    pass
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.kill()
                proc.join()
            conn.close()
        self._conns, self._procs = [], []
        if self._worlds is not None:
            self._worlds.close()
            self._worlds = None

    def __enter__(self) -> ShardedSimulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
