"""Plant service shell: joint command in, measured state and head IMU out.

Without a fresh command (real time: two base periods; lockstep: a vanished planner) the plant
holds its last accepted position, stepping on the wall clock (DESIGN.md safety rules).
"""

from __future__ import annotations

import time

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import ServiceShell
from app.plant.core import Plant, PlantOutput
from app.robot import load_robot
from app.scenario import Scenario


def make_core(scenario: Scenario, clock: RunClock) -> Plant:
    return Plant(load_robot(), scenario.plant, clock.dt)


def run(shell: ServiceShell, plant: Plant, scenario: Scenario, clock: RunClock) -> None:
    shell.subscribe(m.Command)
    shell.subscribe(m.Control)
    shell.wake_on = frozenset({"planner"})  # hold at once when the planner vanishes
    shell.ready()
    shell.extra_stats = lambda: {"refused_commands": plant.refused_commands}
    started = False
    tick = 0
    while True:
        hold = started and (clock.realtime or "planner" in shell.vanished)
        msg = shell.receive(
            2 * clock.dt if hold else clock.input_timeout_s(clock.dt) if started else None
        )
        if isinstance(msg, m.Control):
            if msg.action is m.ControlAction.STOP:
                break
            continue
        if isinstance(msg, m.Command):
            started = True
            tick = msg.tick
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
    return m.PlantState(
        tick=tick,
        t_s=t_s,
        stamp_ns=time.time_ns(),
        q=out.q.tolist(),
        qd=out.qd.tolist(),
        tau=out.tau.tolist(),
        p_WH=out.p_WH.tolist(),
        q_WH=out.q_WH.tolist(),
        f_H=out.f_H.tolist(),
        omega_H=out.omega_H.tolist(),
        refused_commands=refused,
    )
