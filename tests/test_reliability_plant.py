"""The plant service alone on the bus (lockstep), fed by a poisoner playing the planner.

Its own guard refuses and counts commands outside the limits (never follows them) and holds; the
planner's trajectory that goes on meanwhile is stale (dropped and counted, not refused); at rest it
says where it holds (`PlantHold`), and commands planned from there are followed again (the
rejoin). When the planner's liveliness token vanishes it brakes within its limits and holds."""

from __future__ import annotations

import threading
import time

import numpy as np
from runs import REPO, wait_for

from app import messages as m
from app.bus.auth import RunKey
from app.bus.faults import Poisoner
from app.bus.session import free_port
from app.robot import load_robot
from app.runtime import run_service
from app.scenario import load

JOINT = 1  # A1
RAMP_TICKS = 100


def _command(tick: int, dt: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
             epoch: int = 0) -> m.Command:  # fmt: skip
    zeros = (0.0,) * 7
    return m.Command(
        tick=tick, t_s=tick * dt, stamp_ns=time.time_ns(), q=tuple(q.tolist()),
        qd=tuple(qd.tolist()), qdd=tuple(qdd.tolist()), tau=zeros,
        status=m.PlannerStatus.TRACKING, solve_time_us=0.0, active_constraints=(),
        hold_epoch=epoch,
    )  # fmt: skip


def _ramp(first: int, ticks: int, dt: float, q0: np.ndarray, a: np.ndarray, epoch: int):
    """Commands as the planner sends them, accelerating at `a` from rest at `q0` (eq. 11:
    q̇_k = Δq_k/ΔT, q̈_k = (Δq_k − Δq_{k−1})/ΔT², here Δq_k = a·ΔT²·k)."""
    for k in range(1, ticks + 1):
        yield _command(first + k, dt, q0 + a * dt * dt * k * (k + 1) / 2, a * dt * k, a, epoch)


def test_plant_refuses_holds_rejoins_and_holds_when_the_planner_dies():
    port = free_port()
    scenario = load(REPO / "scenarios" / "overhead.toml", ("bus.run=plantonly",))
    plant_bus = scenario.bus.model_copy(update={"listen": [f"tcp/127.0.0.1:{port}"]})
    key = RunKey.generate()  # the poisoner plays the run's planner: it holds the run key
    service = threading.Thread(
        target=run_service, args=(("plant",), scenario, plant_bus, False, key), daemon=True
    )
    service.start()
    poisoner = Poisoner(scenario.bus.model_copy(update={"connect": [f"tcp/127.0.0.1:{port}"]}), key)
    states: list[m.PlantState] = []
    holds: list[m.PlantHold] = []
    subs = [
        poisoner.session.declare_subscriber(
            m.key("plantonly", cls.topic),
            lambda s, cls=cls, into=into: into.append(m.decode(cls, s.payload.to_bytes())),
        )
        for cls, into in ((m.PlantState, states), (m.PlantHold, holds))
    ]
    robot = load_robot()
    limits, dt = robot.limits, scenario.sample_time_s
    try:
        wait_for(lambda: any(r.ok is not None for r in poisoner.session.liveliness().get(
            m.key("plantonly", "alive/plant"), timeout=1.0)))  # fmt: skip
        poisoner.pretend_alive("planner")
        q0 = robot.q_home.copy()
        a = np.zeros(7)
        a[JOINT] = 0.5 * limits.qdd_max[JOINT]
        for cmd in _ramp(0, RAMP_TICKS, dt, q0, a, epoch=0):
            poisoner.publish(cmd)
        q = q0 + a * dt * dt * RAMP_TICKS * (RAMP_TICKS + 1) / 2
        qd = a * dt * RAMP_TICKS
        beyond = [q.copy(), q.copy(), q.copy(), q.copy()]
        beyond[0][JOINT] = limits.q_max[JOINT] + 0.1  # past the hardware stop
        beyond[1][JOINT] += 10 * limits.qd_max[JOINT] * dt  # a jump no speed could make
        tick = RAMP_TICKS + 1
        poisoner.publish(_command(tick, dt, beyond[0], qd, a))  # refused: the plant holds
        # the planner's trajectory goes on, planned before the hold: stale, each steps the hold
        for cmd in _ramp(tick, 80, dt, q, a, epoch=0):
            poisoner.publish(cmd)
        tick += 80
        wait_for(lambda: holds and states and states[-1].tick >= tick)
        hold = holds[0]
        assert (hold.hold_epoch, hold.reason) == (1, "refused_command"), hold
        assert states[-1].refused_commands == 1 and states[-1].status is m.PlantStatus.HOLDING
        # hostile commands marked with this hold are judged by the guard, and refused too
        hostile = [
            _command(tick + 1, dt, beyond[1], qd, a, epoch=1),
            _command(tick + 2, dt, beyond[2], 2 * limits.qd_max, a, epoch=1),
            _command(tick + 3, dt, beyond[3], qd, 3 * limits.qdd_max, epoch=1),
        ]
        for cmd in hostile:
            poisoner.publish(cmd)
        tick += len(hostile)
        # the rejoin: commands planned from rest where the plant holds, marked with its hold
        q_track = np.asarray(hold.q_track)
        for cmd in _ramp(tick, 50, dt, q_track, -a, epoch=1):
            poisoner.publish(cmd)
        tick += 50
        wait_for(lambda: states[-1].tick >= tick)
        rejoined = states[-1]
        n_before = len(states)
        poisoner.pretend_death()  # the planner is gone: the plant must brake and hold
        wait_for(lambda: len(states) > n_before + 150)
    finally:
        poisoner.control(m.ControlAction.STOP)
        service.join(timeout=10.0)
        for sub in subs:
            sub.undeclare()
        poisoner.close()
    assert not service.is_alive()
    assert rejoined.refused_commands == 1 + len(hostile), rejoined
    assert rejoined.status is m.PlantStatus.FOLLOWING and rejoined.hold_epoch == 1, rejoined
    last_ramp = q_track - a * dt * dt * 50 * 51 / 2
    assert abs(rejoined.q[JOINT] - last_ramp[JOINT]) < 1e-3, (rejoined.q[JOINT], last_ramp)
    assert states[-1].hold_epoch == 2 and states[-1].refused_commands == rejoined.refused_commands
    q_meas = np.array([s.q for s in states])
    qd_meas = np.array([s.qd for s in states])
    assert np.all((q_meas >= limits.q_min) & (q_meas <= limits.q_max))
    assert np.all(np.abs(qd_meas) <= limits.qd_max)
    assert q_meas[:, JOINT].max() < q[JOINT] + 0.5 * qd[JOINT] ** 2 / limits.qdd_max[JOINT] + 0.01
    held = q_meas[-50:]
    assert np.all(np.abs(qd_meas[-50:]) < 1e-3)  # at rest
    assert np.ptp(held, axis=0).max() < 1e-4  # and holding position
    assert held[-1, JOINT] > q0[JOINT] + 0.5 * (q[JOINT] - q0[JOINT])  # where it was, not home
