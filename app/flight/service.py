"""Flight service shell: paces the run and publishes the aircraft cue (docs/runtime.md).

Headless: tick k is published once the plant's state of tick k − W has arrived (credit window W).
Real time: tick k is published at t0 + k·ΔT; lateness and deadline misses are counted. A live
cue stream (cue_source 'fgnetfdm') is always real time, from its first packet on
(app/flight/live_service.py).
"""

from __future__ import annotations

import numpy as np

from app import messages as m
from app.bus.clock import HEADLESS_WATCHDOG_S, Pacer, RunClock
from app.bus.service import Inputs, ServiceShell
from app.flight import live_service
from app.flight.core import CueSource, make_cue_source
from app.scenario import Scenario


def make_core(scenario: Scenario, clock: RunClock) -> CueSource | live_service.FGNetFDMFeed:
    return make_cue_source(scenario)


def run(
    shell: ServiceShell,
    source: CueSource | live_service.FGNetFDMFeed,
    scenario: Scenario,
    clock: RunClock,
) -> Inputs:
    shell.subscribe(m.PlantState)
    shell.subscribe(m.Control)
    shell.ready()
    control = _Control()
    while not (control.started or control.stopped):
        control.handle((yield None))
    if control.started and isinstance(source, live_service.FGNetFDMFeed):
        yield from live_service.fly(shell, source, clock, control)
    elif control.started:
        yield from _fly(shell, source, clock, control)
    while not control.stopped:  # stay alive (a vanished flight means a fault) until the run stops
        control.handle((yield None))
    shell.maybe_publish_stats(shell.last_tick, clock.t_s(shell.last_tick), force=True)


def _fly(shell: ServiceShell, source: CueSource, clock: RunClock, control: _Control) -> Inputs:
    plant_tick = 0
    pacer = Pacer(clock.dt)
    lateness = np.zeros(clock.steps)
    if clock.realtime:
        shell.extra_stats = lambda: lateness_figures(lateness[: max(1, tick)])
    for tick in range(1, clock.steps + 1):
        while True:  # inputs: credits from the plant, control; wait while paused or out of credit
            blocked = control.paused or (
                not clock.realtime and tick > plant_tick + clock.window_ticks
            )
            if blocked:
                timeout = HEADLESS_WATCHDOG_S
            else:  # real time: until the tick is due; lockstep: only what has arrived
                timeout = max(0.0, pacer.until_due(tick)) if clock.realtime else 0.0
            msg = yield timeout
            if isinstance(msg, m.PlantState):
                plant_tick = max(plant_tick, msg.tick)
            was_paused = control.paused
            control.handle(msg)
            if control.stopped or control.halted:
                return
            if was_paused and not control.paused:
                pacer.restart(tick)
            if msg is None and blocked and not control.paused:
                if shell.vanished & {"plant", "planner", "washout"}:
                    return  # downstream died: nothing will release credit again
                if control.stopped:
                    return
            if msg is None and not blocked:
                break
        if clock.realtime:
            late = max(0.0, -pacer.until_due(tick))
            lateness[tick - 1] = late
            if late > clock.dt:
                shell.counters.deadline_misses += 1
        shell.publish(m.from_core(m.Cue, source.step(), tick, clock.t_s(tick)))
        shell.last_tick = tick
        shell.maybe_publish_stats(tick, clock.t_s(tick))


def lateness_figures(lateness_s: np.ndarray) -> dict[str, float]:
    us = lateness_s * 1e6
    return {
        "lateness_us_p50": float(np.percentile(us, 50)),
        "lateness_us_p99": float(np.percentile(us, 99)),
        "lateness_us_max": float(us.max()),
    }


class _Control:
    """The control topic as the flight service sees it: start, pause/resume, stop.

    An emergency stop halts the cues but not the service: its liveliness stays until the run's
    stop, so nobody mistakes the halt for a dead flight."""

    def __init__(self) -> None:
        self.started = self.paused = self.stopped = self.halted = False

    def handle(self, msg: m.Header | None) -> None:
        if not isinstance(msg, m.Control):
            return
        action = msg.action
        if action is m.ControlAction.START:
            self.started = True
        elif action is m.ControlAction.PAUSE:
            self.paused = True
        elif action is m.ControlAction.RESUME:
            self.paused = False
        elif action is m.ControlAction.EMERGENCY_STOP:
            self.halted = True
        else:
            self.stopped = True
