"""Planner service shell: head reference in, joint command out (paper sections II–IV).

With `planner.kind = "mpc"` the reference still paces the ticks, and each tick follows the MPC's
plan (`mpc/plan`, app/mpc/plan.py `PlanSchedule`) instead of tracking the reference: in headless
lockstep a tick waits until its plan has come (so runs repeat exactly), in real time it never
waits (a late plan is stood in for by the previous one, and no plan means braking).

Safety (docs/conventions.md#safety-rules): no fresh valid reference within the watchdog
(planner.watchdog_s in real time, HEADLESS_WATCHDOG_S in lockstep), a vanished flight, washout
or mpc service, or an emergency stop: every joint brakes to standstill within its limits
(`safe_stop`), paced by the wall clock, and holds. A restart is explicit (a new run).
"""

from __future__ import annotations

import collections
import time
from collections.abc import Generator

import numpy as np

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.chain import make_planner, planner_step
from app.mpc.plan import Plan, PlanSchedule
from app.planner.core import Planner, PlannerOutput
from app.scenario import Scenario

UPSTREAM = frozenset({"flight", "washout", "mpc"})
"""Services whose death the planner answers by a safe stop (the launcher lets it)."""


def make_core(scenario: Scenario, clock: RunClock) -> Planner:
    return make_planner(scenario.planner, clock.dt)


def run(shell: ServiceShell, planner: Planner, scenario: Scenario, clock: RunClock) -> Inputs:
    shell.subscribe(m.Reference)
    shell.subscribe(m.Control)
    follower = _PlanFollower(planner, scenario, clock) if scenario.planner.kind == "mpc" else None
    if follower is not None:
        shell.subscribe(m.MpcPlan)
    shell.wake_on = frozenset(UPSTREAM)  # a vanished upstream is noticed at once, not by timeout
    shell.ready()
    shell.extra_stats = lambda: {
        "infeasible_steps": planner.infeasible_steps,
        "safe_stop_steps": planner.safe_stop_steps,
        **(follower.counters() if follower is not None else {}),
    }
    timeout = clock.input_timeout_s(scenario.planner.watchdog_s)
    armed = paused = halted = False
    tick = 0
    while True:
        waiting = follower is not None and bool(follower.waiting)  # lockstep: for a plan
        msg = yield (timeout if armed and not (waiting or paused or halted) else None)
        if isinstance(msg, m.MpcPlan) and follower is not None:
            follower.add(msg)
            for ref, out in follower.ready():
                tick = _publish(shell, ref, out)
            continue
        if isinstance(msg, m.Control):
            if msg.action is m.ControlAction.STOP:
                break
            if msg.action is m.ControlAction.EMERGENCY_STOP and not halted:
                tick = yield from _safe_stop(shell, planner, clock, tick, "emergency_stop")
                halted = True
            paused = msg.action is m.ControlAction.PAUSE
            continue
        if halted:
            continue
        if shell.vanished & UPSTREAM and (yield from shell.stop_arrives(STOP_RACE_S)):
            break  # upstream was stopped, not lost
        if msg is None or shell.vanished & UPSTREAM:
            reason = "upstream_vanished" if shell.vanished & UPSTREAM else "watchdog"
            tick = yield from _safe_stop(shell, planner, clock, tick, reason)
            halted = True
            continue
        if not isinstance(msg, m.Reference):
            continue
        armed = msg.tick < clock.steps  # after the run's last tick no reference is due
        if follower is None:
            tick = _publish(shell, msg, planner_step(planner, msg))
            continue
        follower.waiting.append(msg)
        for ref, out in follower.ready():
            tick = _publish(shell, ref, out)
    shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)


def _publish(shell: ServiceShell, ref: m.Reference, out: PlannerOutput) -> int:
    shell.publish(_command(ref.tick, ref.t_s, out))
    shell.last_tick = ref.tick
    shell.maybe_publish_stats(ref.tick, ref.t_s)
    return ref.tick


class _PlanFollower:
    """The ticks of `kind = "mpc"`: references wait (lockstep) until their plan has come."""

    def __init__(self, planner: Planner, scenario: Scenario, clock: RunClock) -> None:
        self.planner = planner
        self.dt = clock.dt
        self.lockstep = not clock.realtime
        self.schedule = PlanSchedule(scenario.planner.mpc.update_ticks)
        self.waiting: collections.deque[m.Reference] = collections.deque()
        self.refused_plans = 0

    def add(self, msg: m.MpcPlan) -> None:
        if not self.schedule.add(Plan.of(msg, self.dt)):
            self.refused_plans += 1  # not newer than one already held

    def ready(self) -> Generator[tuple[m.Reference, PlannerOutput]]:
        """Each waiting reference whose tick can be planned now, with its command. Lockstep:
        once its plan has come, however long that takes (the MPC's vanishing is a safe stop);
        real time: at once."""
        while self.waiting and (not self.lockstep or self.schedule.has_due(self.waiting[0].tick)):
            ref = self.waiting.popleft()
            points = self.schedule.points(ref.tick)
            yield ref, self.planner.brake() if points is None else self.planner.follow(*points)

    def counters(self) -> dict[str, float]:
        s = self.schedule
        return {
            "late_plans": s.late_plans,
            "fallback_ticks": s.fallback_ticks,
            "braking_ticks": s.braking_ticks,
            "refused_plans": self.refused_plans,
        }


def _safe_stop(
    shell: ServiceShell, planner: Planner, clock: RunClock, tick: int, reason: str
) -> Generator[float | None, m.Header | None, int]:
    """Brake every joint to standstill at the base period of the wall clock; return the last tick.

    The commands go on at ΔT until every joint is at rest; then the planner publishes nothing
    and the plant holds the last commanded position."""
    shell.counters.extra["safe_stop_reason_" + reason] = 1.0
    t_next = time.monotonic()
    while True:
        tick += 1
        out = planner.safe_stop_step()
        shell.publish(_command(tick, clock.t_s(tick), out))
        if not np.any(out.qd):
            break
        t_next += clock.dt
        yield from shell.sleep_until(t_next)
    shell.last_tick = tick
    return tick


def _command(tick: int, t_s: float, out: PlannerOutput) -> m.Command:
    return m.from_core(m.Command, out, tick, t_s)
