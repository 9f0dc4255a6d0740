"""Planning off the loop: new paths, new content and new pedestrians planned in the background.

``PlanRequests`` is the part of ``Simulation`` that takes requests which need a plan and never
plans inside ``step``: each request goes to the ``planning.BackgroundPlanner`` worker process and
takes effect at the start of the first ``step`` after its plan is done. Per pedestrian the newest
request wins (one still queued is cancelled, one already running is dropped when it finishes), and
a newer request keeps what an older pending one asked for and it does not change (a path, then
content: both). A request that changes nothing costs nothing.
"""

from __future__ import annotations

import logging
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

from pacer_plus_core import conventions as cv
from pacer_plus_core.runtime import planning
from pacer_plus_core.trajectory import Trajectory

log = logging.getLogger("pacer_plus.runtime")


@dataclass
class PlanRequest:
    """One pending request of a pedestrian.

    Attributes:
        tick: when the request was made (a new path's time 0, unless its plan comes late).
        trajectory: a new path, or None: the current path on its current clock.
        content, parts: what the new plan shows (for a new path or new content).
        future: the plan in the worker: ``(PlanResult, warnings, seconds, ReferencePool)``.
        add: ``Simulation.add``'s keywords for a pedestrian that does not exist yet (None: an update).
    """

    tick: int
    trajectory: Trajectory | None
    content: object
    parts: object
    future: Future
    add: dict | None = field(default=None)


class PlanRequests:
    """``request_path``, ``request_content``, ``request_add`` and their collection (see the module docstring).

    Mixed into ``Simulation``, whose ``planner``, ``pedestrians``, ``tick``, ``timing``, ``add``,
    ``_get``, ``_apply_plan``, ``_turned``, ``_warn``, ``_start_blend`` and ``_physics`` it uses;
    ``_pending`` (pid → ``PlanRequest``) and ``_plan_lock`` are its own state.
    """

    def pending(self, pid: str) -> bool:
        """Whether a request for ``pid`` is still planning (a requested pedestrian exists once it is done)."""
        return str(pid) in self._pending

    def request_path(self, pid: str, trajectory: Trajectory) -> bool:
        """Move a pedestrian onto a new path without stalling ``step``: planned in a worker process.

        The pedestrian keeps following its current plan until the new one is ready (applied at the
        start of the next ``step`` after it is done; a kinematic body blends in as ``update`` does,
        trajectory times counting from this call, or from ``planning.MAX_PLAN_LAG_S`` before the
        plan takes over if it comes later; ``planner.lag_figures()``). A path identical to the one
        followed or last requested (same times and points) costs nothing.

        Returns:
            Whether a plan was started (False for an identical path).
        """
        return self._request(str(pid), trajectory=trajectory)

    def request_content(self, pid: str, content, parts=None) -> bool:
        """Show new content (``update(content=..., parts=...)``) without stalling ``step``.

        Planned in the worker on the current path and clock (or on a new path still pending); the
        content starts 0.5 s after the request. Returns whether a plan was started.
        """
        return self._request(str(pid), content=content, parts=parts)

    def request_add(self, pid: str, trajectory: Trajectory, **kwargs) -> None:
        """Add a pedestrian (``add``'s keywords) once its plan, made in the worker, is ready.

        It appears at its ``start_time`` (default: now), or when its plan takes over if that comes
        later (its path then starts there). A newer ``request_add`` for the same id replaces this
        one; ``request_path`` / ``request_content`` before it exists change what it will be.

        Raises:
            ValueError: a bad id or start time (as ``add`` raises them, before anything is planned).
        """
        pid = str(pid)
        self._check_new(pid, kwargs.get("start_time"))
        start = self.time if kwargs.get("start_time") is None else float(kwargs["start_time"])
        kw = {**kwargs, "start_time": start}
        with self._plan_lock:
            self._queue_add(pid, self.tick, trajectory, kw)

    def _queue_add(self, pid: str, tick: int, trajectory: Trajectory, kw: dict) -> None:
        """Plan the pedestrian ``kw`` describes (``add``'s keywords) in the worker, replacing a pending request."""
        future = self.planner.submit(trajectory, kw.get("content"), kw.get("parts"), kw.get("content_start"))
        self._replace(pid, PlanRequest(tick, trajectory, kw.get("content"), kw.get("parts"), future, add=kw))

    def _replace(self, pid: str, req: PlanRequest) -> None:
        old = self._pending.get(pid)
        if old is not None:  # a stale request still queued never runs (one already running is dropped)
            old.future.cancel()
        self._pending[pid] = req

    def _request(self, pid: str, trajectory: Trajectory | None = None, content=None, parts=None) -> bool:
        with self._plan_lock:  # requests may come from another thread than ``step`` (a ROS callback)
            old = self._pending.get(pid)
            if old is not None and old.add is not None:  # not there yet: the pedestrian to add changes
                kw = {**old.add, "content": content if content is not None else old.add.get("content"),
                      "parts": parts if parts is not None else old.add.get("parts")}  # fmt: skip
                self._queue_add(pid, old.tick, trajectory if trajectory is not None else old.trajectory, kw)
                return True
            p = self._get(pid)
            new_content = content is not None or parts is not None
            if not new_content:  # a path alone: identical to the one followed or pending costs nothing
                followed = old.trajectory if old is not None and old.trajectory is not None else p.trajectory
                if planning.same_path(followed, trajectory):
                    return False
            show = content if content is not None else (old.content if old is not None else p.content)
            part = parts if parts is not None else (old.parts if old is not None else p.parts)
            if trajectory is None and old is not None and old.trajectory is not None:
                trajectory, tick = old.trajectory, old.tick  # new content on a new path still planning
            else:
                tick = self.tick
            if trajectory is not None:
                future = self.planner.submit(self._turned(p, trajectory), show, part)
            else:  # the current path and clock; the content from 0.5 s after now
                tau = (self.tick - p.offset_tick) / cv.CONTROL_HZ
                future = self.planner.submit(p.trajectory, show, part, tau + 0.5)
            self._replace(pid, PlanRequest(tick, trajectory, show, part, future))
        return True

    def _collect_plans(self) -> None:
        """Apply the requests whose plans are done (only each pedestrian's newest request)."""
        for pid, req in list(self._pending.items()):
            with self._plan_lock:
                if not req.future.done() or req.future.cancelled() or self._pending.get(pid) is not req:
                    continue  # still planning, or replaced by a newer request meanwhile
                del self._pending[pid]
            try:
                result, warnings, seconds, pool = req.future.result()
            except (ValueError, BrokenProcessPool) as exc:  # a bad path, or the worker died (the next starts anew)
                self._drop(pid, req, exc)
                continue
            self.timing["planner"] += seconds
            self.planner.took_over((self.tick - req.tick) / cv.CONTROL_HZ)
            if req.add is not None:
                self.add(pid, req.trajectory, **{**req.add, "start_time": max(req.add["start_time"], self.time)},
                         _planned=(result, warnings, pool))  # fmt: skip
                continue
            p = self.pedestrians.get(pid)
            if p is None:  # removed meanwhile
                continue
            for w in warnings:
                self._warn(p, w)
            shown = (p.pos.copy(), p.rot.copy(), p.hinge.copy())
            p.content, p.parts = req.content, req.parts
            if req.trajectory is not None:
                tick = max(req.tick, self.tick - round(planning.MAX_PLAN_LAG_S * cv.CONTROL_HZ))  # late: afresh
                p.trajectory = req.trajectory
                self._apply_plan(p, result, offset_tick=tick, blend=True, pool=pool)
            else:  # new content on the same path and clock
                self._apply_plan(p, result, offset_tick=p.offset_tick, blend=True, pool=pool)
            if p.active and not self._physics(p):
                self._start_blend(p, shown)

    def _drop(self, pid: str, req: PlanRequest, exc: Exception) -> None:
        """A request whose plan failed: said in one logged line (and the pedestrian's warnings)."""
        what = "pedestrian not added" if req.add is not None else "path dropped"
        p = self.pedestrians.get(pid)
        if p is not None:
            self._warn(p, f"{what} ({exc or 'the planner process died'})")
        else:
            log.warning("pedestrian %s: %s (%s)", pid, what, exc or "the planner process died")
