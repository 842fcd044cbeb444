"""Plant service shell: joint command in, measured state and head IMU out.

Without a fresh command (real time: for `plant.command_timeout_s`; lockstep: a vanished planner)
the plant holds — brakes to standstill within its limits, then holds the position — stepping
each base period of the wall clock and publishing those states on the following ticks (DESIGN.md
safety rules). A state carries its command's tick, or the next free tick if held ticks overran it.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.plant.core import Plant, PlantOutput
from app.robot import load_robot
from app.scenario import Scenario


def make_core(scenario: Scenario, clock: RunClock) -> Plant:
    return Plant(load_robot(), scenario.plant, clock.dt)


def run(shell: ServiceShell, plant: Plant, scenario: Scenario, clock: RunClock) -> Inputs:
    shell.subscribe(m.Command)
    shell.subscribe(m.Control)
    shell.wake_on = frozenset({"planner"})  # hold at once when the planner vanishes
    shell.ready()
    shell.extra_stats = lambda: {"refused_commands": plant.refused_commands}
    started = False
    tick = 0
    last_command = time.monotonic()
    while True:
        silent = time.monotonic() - last_command > scenario.plant.command_timeout_s
        if "planner" in shell.vanished and (yield from shell.stop_arrives(STOP_RACE_S)):
            break  # the planner was stopped, not lost
        due = tick < clock.steps  # after the run's last tick a silent planner is no fault
        hold = started and ("planner" in shell.vanished or (clock.realtime and silent and due))
        if hold:
            timeout = clock.dt
        elif started and clock.realtime and due:
            timeout = max(0.0, last_command + scenario.plant.command_timeout_s - time.monotonic())
        else:
            timeout = None
        msg = yield timeout
        if isinstance(msg, m.Control):
            if msg.action is m.ControlAction.STOP:
                break
            continue
        if isinstance(msg, m.Command):
            if not started:  # the robot starts at rest where the first command's step begins
                with contextlib.suppress(ValueError):  # outside the limits: at home, refused
                    plant.start_at(np.subtract(msg.q, np.multiply(clock.dt, msg.qd)))  # (11)
            started, last_command = True, time.monotonic()
            tick = max(msg.tick, tick + 1)  # after held ticks that overran it, the next free one
            out = plant.step(msg.q, msg.qd, msg.qdd)
        elif hold:
            tick += 1
            out = plant.step()
        else:
            continue
        shell.publish(_state(tick, clock.t_s(tick), out, plant.refused_commands))
        shell.maybe_publish_stats(tick, clock.t_s(tick))
    shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)


def _state(tick: int, t_s: float, out: PlantOutput, refused: int) -> m.PlantState:
    return m.from_core(m.PlantState, out, tick, t_s, refused_commands=refused)
