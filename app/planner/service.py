"""Planner service shell: head reference in, joint command out (paper sections II–IV).

Safety (DESIGN.md): no fresh valid reference within the watchdog (planner.watchdog_s in real time,
HEADLESS_WATCHDOG_S in lockstep), a vanished flight or washout service, or an emergency stop:
every joint brakes to standstill within its limits (`safe_stop`), paced by the wall clock, and
holds. A restart is explicit (a new run).
"""

from __future__ import annotations

import time
from collections.abc import Generator

import numpy as np

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.planner.core import Planner, PlannerOutput
from app.planner.start import start_position
from app.robot import load_robot
from app.scenario import Scenario

UPSTREAM = {"flight", "washout"}


def make_core(scenario: Scenario, clock: RunClock) -> Planner:
    return Planner(load_robot(), scenario.planner, clock.dt)


def run(shell: ServiceShell, planner: Planner, scenario: Scenario, clock: RunClock) -> Inputs:
    shell.subscribe(m.Reference)
    shell.subscribe(m.Control)
    shell.wake_on = frozenset(UPSTREAM)  # a vanished upstream is noticed at once, not by timeout
    shell.ready()
    shell.extra_stats = lambda: {
        "infeasible_steps": planner.infeasible_steps,
        "safe_stop_steps": planner.safe_stop_steps,
    }
    timeout = clock.input_timeout_s(scenario.planner.watchdog_s)
    armed = paused = halted = False
    tick = 0
    while True:
        msg = yield (timeout if armed and not (paused or halted) else None)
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
        if not armed and tick == 0:  # the first reference: start at rest with the head there
            planner.start_at(start_position(planner.robot, np.asarray(msg.p_WH), msg.q_WH))
        tick = msg.tick
        armed = tick < clock.steps  # after the run's last tick no reference is due
        out = planner.step(
            np.asarray(msg.p_WH),
            np.asarray(msg.q_WH),
            np.asarray(msg.v_WH),
            np.asarray(msg.omega_WH),
        )
        shell.publish(_command(tick, msg.t_s, out))
        shell.last_tick = tick
        shell.maybe_publish_stats(tick, msg.t_s)
    shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)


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
