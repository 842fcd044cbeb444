"""The plant service with `plant.kind = "rsi"`: the bridge to a KUKA controller (docs/rsi.md).

`make_core` builds the bridge before the run starts: it reads the ETHERNET config, computes the
run's start pose (`chain.run_start_pose`), binds `plant.rsi.listen`, and waits until the
controller's RSI has sent its first cycle and the approach move has brought the robot to the
start pose (or `approach = "refuse"` found it there): only then does the run begin. From then on
the link's thread (`link.py`) answers every controller cycle on its own; this loop only moves
messages:

- a `Command` becomes the newest command of the core (`BridgeCore.command`), and a
  `PlantState` of the command's tick is published from the newest measured cycle
  (`kinematics.py`: head pose, IMU figures and torque from the measured motion);
- `stop`, `emergency_stop`, or a vanished planner: the core brakes to rest within the limits and
  sets the stop flag (`BridgeCore.stop`); the loop waits for it (a vanished planner or an
  emergency stop then fails the run);
- the link's failure (the controller silent for `timeout_s`, RSI restarted) fails the run:
  `RunFailed`, one line.

Which clock drives the ticks: the flight's. The run stays paced by the flight service at
ΔT = 4 ms of this machine's clock (app/bus/clock.py); the controller's cycle is what the bridge
answers, from its playout buffer of commands (`bridge.py`). The two clocks drift apart by their
rates' difference (ppm): now and then a cycle finds no command and repeats the last one, or the
buffer overflows and drops the oldest; both are counted.
"""

from __future__ import annotations

import gc
import threading
import time

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import STOP_RACE_S, Inputs, ServiceShell
from app.chain import run_start_pose
from app.errors import ConfigError, RunFailed, StartupError
from app.plant.rsi.bridge import BridgeCore, Phase
from app.plant.rsi.ethernet import read_ethernet_config
from app.plant.rsi.kinematics import MeasuredMotion, MeasuredState
from app.plant.rsi.link import RsiLink, raise_priority
from app.plant.rsi.protocol import Rob
from app.robot import load_robot
from app.scenario import REPO, Scenario

IPO_FAST_S = 0.004
"""The controller's cycle with `#IPO_FAST`, s: the run's ΔT must be it."""
CONNECT_S = 30.0
"""How long `make_core` waits for the controller's first cycle, s."""
STOPPED_S = 30.0
"""How long the loop waits for the robot at rest and the stop flag sent, s (the longest brake
from q̇_max at q̈_max is under 2 s)."""


class RsiPlant:
    """The bridge of a run: core, link, and the newest measured state (from the link's thread)."""

    def __init__(self, core: BridgeCore, motion: MeasuredMotion) -> None:
        self.core, self._motion = core, motion
        self.link: RsiLink
        self.state: MeasuredState = motion.update(core.measured, IPO_FAST_S)
        self._ipoc = -1
        self.ready = threading.Event()

    def on_cycle(self, rob: Rob) -> None:
        """After each answer (link thread): the measured state; `ready` once at the start pose."""
        dt = IPO_FAST_S if self._ipoc < 0 else max(1, rob.ipoc - self._ipoc) / 1000.0
        self._ipoc = rob.ipoc
        self.state = self._motion.update(self.core.measured, dt)
        if self.core.phase in (Phase.READY, Phase.FOLLOWING, Phase.FAILED):
            self.ready.set()


def make_core(scenario: Scenario, clock: RunClock) -> RsiPlant:
    config = scenario.plant.rsi
    if not clock.realtime:
        raise ConfigError("plant.kind = 'rsi' drives a real robot: the run must be real time "
                          "(rms run --realtime)")  # fmt: skip
    if abs(clock.dt - IPO_FAST_S) > 1e-9:
        raise ConfigError(f"plant.kind = 'rsi': sample_time_s = {clock.dt} must be "
                          f"{IPO_FAST_S} (the controller's #IPO_FAST cycle)")  # fmt: skip
    try:
        ethernet = read_ethernet_config(REPO / config.config)
    except ConfigError as err:
        raise ConfigError(f"plant.rsi.config = {config.config!r}: {err}") from None
    host, _, port = config.listen.rpartition(":")
    robot = load_robot()
    late_cycles = round(scenario.plant.command_timeout_s / clock.dt)
    core = BridgeCore(robot, config, clock.dt, run_start_pose(scenario, robot), late_cycles)
    plant = RsiPlant(core, MeasuredMotion(robot, core.q_start))
    plant.link = RsiLink(core, ethernet, (host, int(port)), config.controller, config.timeout_s,
                         on_cycle=plant.on_cycle, priority=config.priority)  # fmt: skip
    gc.collect()  # as app.runtime.freeze_heap, before the link answers: a full collection
    gc.freeze()  # later would hold the interpreter lock for tens of ms, many cycles
    plant.link.start()
    if not plant.ready.wait(CONNECT_S + 600.0 * (config.approach == "move")):
        plant.link.close()
        raise StartupError(f"plant.rsi.listen = {config.listen!r}: no RSI cycle from "
                           f"{config.controller} within {CONNECT_S} s, or the approach move did "
                           "not end")  # fmt: skip
    return plant  # a bridge that failed at start ('refuse') fails the run when it begins


def run(shell: ServiceShell, plant: RsiPlant, scenario: Scenario, clock: RunClock) -> Inputs:
    core, link = plant.core, plant.link
    shell.subscribe(m.Command)
    shell.subscribe(m.Control)
    shell.wake_on = frozenset({"planner"})
    shell.ready()
    shell.extra_stats = lambda: _counters(plant)
    # every thread that shares the interpreter lock with the link's (link.py), Zenoh's included
    raise_priority(scenario.plant.rsi.priority - 1, whole_process=True)
    tick, why, begun = 0, "", False
    try:
        while not (link.failure and begun):  # a failure at start ('refuse') fails the run begun
            if link.failure and time.monotonic() - link.last_arrival > STOPPED_S:
                break  # no run began

            if "planner" in shell.vanished and not (yield from shell.stop_arrives(STOP_RACE_S)):
                why = "the planner vanished"
                break
            msg = yield 0.05
            begun = begun or isinstance(msg, m.Command)
            if isinstance(msg, m.Control):
                begun = begun or msg.action is m.ControlAction.START
                if msg.action is m.ControlAction.STOP:
                    break
                if msg.action is m.ControlAction.EMERGENCY_STOP:
                    why = "emergency stop"
                    break
            elif isinstance(msg, m.Command):
                core.command(msg.q)
                tick = max(msg.tick, tick + 1)
                shell.publish(m.from_core(m.PlantState, plant.state, tick, clock.t_s(tick)))
                shell.maybe_publish_stats(tick, clock.t_s(tick))
        core.stop()
        deadline = time.monotonic() + STOPPED_S
        while core.phase not in (Phase.STOPPED, Phase.FAILED) and time.monotonic() < deadline:
            if time.monotonic() - link.last_arrival > scenario.plant.rsi.timeout_s:
                break  # no controller to stop: it broke off RSI itself
            yield from shell.sleep_until(time.monotonic() + 0.02)
        yield from shell.sleep_until(time.monotonic() + 0.05)  # more cycles carry the stop flag
        shell.maybe_publish_stats(tick, clock.t_s(tick), force=True)
    finally:
        link.close()
    if why or link.failure:
        raise RunFailed(f"plant (rsi): {link.failure or why}")


def _counters(plant: RsiPlant) -> dict[str, float]:
    core, link = plant.core, plant.link
    return {
        "rsi_cycles": core.cycles,
        "rsi_repeated_corrections": core.repeated,
        "rsi_skipped_commands": core.skipped,
        "rsi_limited_corrections": core.limited,
        "rsi_restarts": core.restarts,
        "rsi_realtime": float(link.realtime),
        "rsi_controller_delay": core.delay,
        **{f"rsi_refused_{reason}": count for reason, count in link.refused.items()},
        **{f"rsi_answer_{name}_us": value for name, value in link.latency_us().items()},
    }
