"""Plant service shell: joint command in, measured state and head IMU out.

Without a fresh command (real time: for `plant.command_timeout_s`; lockstep: a vanished planner)
or after refusing one, the plant holds — brakes to standstill within its limits, then holds the
position (docs/conventions.md#safety-rules) — stepping each base period of the wall clock while it
brakes and publishing those states on the following ticks; a state carries its command's tick,
or the next free tick if held ticks overran it. At rest it publishes `PlantHold` (where it
holds) and steps no more (nothing moves) until the planner's rejoin commands come; commands
planned before that hold are stale and dropped, counted (docs/runtime.md#the-plants-hold-and-the-
rejoin). In lockstep a stale command steps the hold instead, so the ticks go on.

While the run is paused no command is due: no timeout hold (a hold under way still brakes to
rest). After a resume the first command is due within the timeout plus `RESUME_GRACE_S`.
"""

from __future__ import annotations

import math
import time

from app import messages as m
from app.bus.clock import RESUME_GRACE_S, RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.chain import make_plant, plant_step, start_plant
from app.plant.core import Plant, PlantOutput
from app.scenario import Scenario


def make_core(scenario: Scenario, clock: RunClock) -> Plant:
    if scenario.plant.kind == "rsi":  # the real robot, through its controller (docs/rsi.md)
        from app.plant.rsi.service import make_core as make_bridge

        return make_bridge(scenario, clock)  # type: ignore[return-value]
    return make_plant(scenario.plant, clock.dt)


def run(shell: ServiceShell, plant: Plant, scenario: Scenario, clock: RunClock) -> Inputs:
    if scenario.plant.kind == "rsi":
        from app.plant.rsi import service as bridge

        return (yield from bridge.run(shell, plant, scenario, clock))  # type: ignore[arg-type]
    shell.subscribe(m.Command)
    shell.subscribe(m.Control)
    shell.wake_on = frozenset({"planner"})  # hold at once when the planner vanishes
    shell.ready()
    counts = {"stale_commands": 0}
    shell.extra_stats = lambda: {
        "refused_commands": plant.refused_commands,
        "holds": plant.hold_epoch,
        **counts,
    }
    timeout_s = scenario.plant.command_timeout_s
    started = paused = False
    tick = announced = begun = 0
    reason = ""
    expect_by = math.inf
    """Monotonic time by which the next command is due (real time, once started)."""
    while True:
        if "planner" in shell.vanished and (yield from shell.stop_arrives(STOP_RACE_S)):
            break  # the planner was stopped, not lost
        lost = "planner" in shell.vanished
        now = time.monotonic()
        following = plant.status is m.PlantStatus.FOLLOWING
        due = clock.realtime and started and following and not paused and tick < clock.steps
        braking = clock.realtime and plant.status is m.PlantStatus.BRAKING
        hold = started and (lost or braking or (due and now > expect_by))
        msg = yield (clock.dt if hold else max(0.0, expect_by - now) if due else None)
        if isinstance(msg, m.Control):
            if msg.action is m.ControlAction.STOP:
                break
            if msg.action is m.ControlAction.PAUSE:
                paused = True
            elif msg.action is m.ControlAction.RESUME and paused:
                paused = False
                expect_by = time.monotonic() + timeout_s + RESUME_GRACE_S
            continue
        if isinstance(msg, m.Command):
            if not started:
                start_plant(plant, msg, clock.dt)
            stale = msg.hold_epoch < plant.hold_epoch  # planned before this hold began
            if stale:
                counts["stale_commands"] += 1
                if clock.realtime:
                    continue  # the hold runs on its own clock until the planner rejoins
            started = True
            expect_by = time.monotonic() + timeout_s
            tick = max(msg.tick, tick + 1)  # after held ticks that overran it, the next free one
            out = plant.step() if stale else plant_step(plant, msg)
        elif hold:
            tick += 1
            out = plant.step()
        else:
            continue
        if plant.hold_epoch > begun:  # a hold began this tick
            begun, reason = plant.hold_epoch, "planner_vanished" if lost else plant.hold_reason
        t_s = clock.t_s(tick)
        shell.publish(_state(tick, t_s, out, plant))
        if plant.status is m.PlantStatus.HOLDING and plant.hold_epoch > announced:
            announced = plant.hold_epoch
            shell.publish(_hold(tick, t_s, plant, reason))
        shell.maybe_publish_stats(tick, t_s)
    shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)


def _state(tick: int, t_s: float, out: PlantOutput, plant: Plant) -> m.PlantState:
    return m.from_core(m.PlantState, out, tick, t_s, refused_commands=plant.refused_commands,
                       status=plant.status, hold_epoch=plant.hold_epoch)  # fmt: skip


def _hold(tick: int, t_s: float, plant: Plant, reason: str) -> m.PlantHold:
    return m.PlantHold(tick=tick, t_s=t_s, stamp_ns=time.time_ns(), hold_epoch=plant.hold_epoch,
                       reason=reason, q_track=tuple(plant.q_track.tolist()))  # fmt: skip
