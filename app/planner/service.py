"""Planner service shell: head reference in, joint command out (paper sections II–IV).

Safety (docs/conventions.md#safety-rules): no fresh valid reference within the watchdog
(planner.watchdog_s in real time, HEADLESS_WATCHDOG_S in lockstep), a vanished flight or washout
service, or an emergency stop: every joint brakes to standstill within its limits (`safe_stop`),
paced by the wall clock, and holds. A restart is explicit (a new run).

Pause: no reference is due, the watchdog waits; after a resume the first reference may take
`RESUME_GRACE_S` longer. A `PlantHold` (the plant held and is at rest) makes the planner start
again from rest where the plant holds, its commands marked with that hold
(docs/runtime.md#the-plants-hold-and-the-rejoin).
"""

from __future__ import annotations

import math
import time
from collections.abc import Generator

import numpy as np

from app import messages as m
from app.bus.clock import RESUME_GRACE_S, RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.chain import make_planner, planner_step, start_planner
from app.planner.core import Planner, PlannerOutput
from app.scenario import Scenario

UPSTREAM = {"flight", "washout"}


def make_core(scenario: Scenario, clock: RunClock) -> Planner:
    return make_planner(scenario.planner, clock.dt)


def run(shell: ServiceShell, planner: Planner, scenario: Scenario, clock: RunClock) -> Inputs:
    shell.subscribe(m.Reference)
    shell.subscribe(m.Control)
    shell.subscribe(m.PlantHold)
    shell.wake_on = frozenset(UPSTREAM)  # a vanished upstream is noticed at once, not by timeout
    shell.ready()
    shell.extra_stats = lambda: {
        "infeasible_steps": planner.infeasible_steps,
        "safe_stop_steps": planner.safe_stop_steps,
        "rejoins": planner.rejoins,
    }
    watchdog_s = clock.input_timeout_s(scenario.planner.watchdog_s)
    armed = paused = halted = False
    deadline = math.inf
    """Monotonic time by which the next reference is due, once armed."""
    tick = epoch = 0
    while True:
        watching = armed and not (paused or halted)
        msg = yield (max(0.0, deadline - time.monotonic()) if watching else None)
        if isinstance(msg, m.Control):
            if msg.action is m.ControlAction.STOP:
                break
            if msg.action is m.ControlAction.EMERGENCY_STOP and not halted:
                tick = yield from _safe_stop(shell, planner, clock, tick, epoch, "emergency_stop")
                halted = True
            elif msg.action is m.ControlAction.PAUSE:
                paused = True
            elif msg.action is m.ControlAction.RESUME and paused:
                paused = False
                deadline = time.monotonic() + watchdog_s + RESUME_GRACE_S
            continue
        if halted:
            continue
        if isinstance(msg, m.PlantHold):
            if msg.hold_epoch > epoch:  # the plant held and is at rest: go on from there
                planner.rejoin(np.asarray(msg.q_track))
                epoch = msg.hold_epoch
            continue
        if shell.vanished & UPSTREAM and (yield from shell.stop_arrives(STOP_RACE_S)):
            break  # upstream was stopped, not lost
        if msg is None or shell.vanished & UPSTREAM:
            reason = "upstream_vanished" if shell.vanished & UPSTREAM else "watchdog"
            tick = yield from _safe_stop(shell, planner, clock, tick, epoch, reason)
            halted = True
            continue
        if not isinstance(msg, m.Reference):
            continue
        if not armed and tick == 0:  # the first reference: start at rest with the head there
            start_planner(planner, msg)
        tick = msg.tick
        armed = tick < clock.steps  # after the run's last tick no reference is due
        deadline = time.monotonic() + watchdog_s
        shell.publish(_command(tick, msg.t_s, planner_step(planner, msg), epoch))
        shell.last_tick = tick
        shell.maybe_publish_stats(tick, msg.t_s)
    shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)


def _safe_stop(
    shell: ServiceShell, planner: Planner, clock: RunClock, tick: int, epoch: int, reason: str
) -> Generator[float | None, m.Header | None, int]:
    """Brake every joint to standstill at the base period of the wall clock; return the last tick.

    The commands go on at ΔT until every joint is at rest; then the planner publishes nothing
    and the plant holds the last commanded position."""
    shell.counters.extra["safe_stop_reason_" + reason] = 1.0
    t_next = time.monotonic()
    while True:
        tick += 1
        out = planner.safe_stop_step()
        shell.publish(_command(tick, clock.t_s(tick), out, epoch))
        if not np.any(out.qd):
            break
        t_next += clock.dt
        yield from shell.sleep_until(t_next)
    shell.last_tick = tick
    return tick


def _command(tick: int, t_s: float, out: PlannerOutput, epoch: int) -> m.Command:
    return m.from_core(m.Command, out, tick, t_s, hold_epoch=epoch)
