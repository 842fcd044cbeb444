"""The plant service alone on the bus, fed by a poisoner playing the planner.

Its own guard refuses and counts commands outside the limits (never follows them), and when the
planner's liveliness token vanishes it brakes within its limits and holds position."""

from __future__ import annotations

import threading
import time

import numpy as np

from app import messages as m
from app.bus.auth import RunKey
from app.bus.faults import Poisoner
from app.robot import load_robot
from app.runtime import free_port, run_service
from app.scenario import load
from tests.reliability_helpers import REPO

JOINT = 1  # A1
RAMP_TICKS = 100


def _command(tick: int, dt: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> m.Command:
    zeros = (0.0,) * 7
    return m.Command(
        tick=tick, t_s=tick * dt, stamp_ns=time.time_ns(), q=tuple(q.tolist()),
        qd=tuple(qd.tolist()), qdd=tuple(qdd.tolist()), tau=zeros,
        status=m.PlannerStatus.TRACKING, solve_time_us=0.0, active_constraints=(),
    )  # fmt: skip


def _wait_for(predicate, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_plant_refuses_out_of_limit_commands_and_holds_when_the_planner_dies():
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
    sub = poisoner.session.declare_subscriber(
        m.key("plantonly", "plant/state"),
        lambda s: states.append(m.decode(m.PlantState, s.payload.to_bytes())),
    )
    robot = load_robot()
    limits, dt = robot.limits, scenario.sample_time_s
    try:
        _wait_for(lambda: any(r.ok is not None for r in poisoner.session.liveliness().get(
            m.key("plantonly", "alive/plant"), timeout=1.0)))  # fmt: skip
        poisoner.pretend_alive("planner")
        q0 = robot.q_home.copy()
        a = np.zeros(7)
        a[JOINT] = 0.5 * limits.qdd_max[JOINT]
        # accelerate A1 from rest, commands as the planner sends them (eq. 11: q̇_k = Δq_k/ΔT,
        # q̈_k = (Δq_k − Δq_{k−1})/ΔT², here Δq_k = a·ΔT²·k)
        for k in range(1, RAMP_TICKS + 1):
            poisoner.publish(_command(k, dt, q0 + a * dt * dt * k * (k + 1) / 2, a * dt * k, a))
        q = q0 + a * dt * dt * RAMP_TICKS * (RAMP_TICKS + 1) / 2
        qd = a * dt * RAMP_TICKS
        beyond = [q.copy(), q.copy(), q.copy(), q.copy()]
        beyond[0][JOINT] = limits.q_max[JOINT] + 0.1  # past the hardware stop
        beyond[1][JOINT] += 10 * limits.qd_max[JOINT] * dt  # a jump no speed could make
        hostile = [
            _command(RAMP_TICKS + 1, dt, beyond[0], qd, a),
            _command(RAMP_TICKS + 2, dt, beyond[1], qd, a),
            _command(RAMP_TICKS + 3, dt, beyond[2], 2 * limits.qd_max, a),
            _command(RAMP_TICKS + 4, dt, beyond[3], qd, 3 * limits.qdd_max),
        ]
        for cmd in hostile:
            poisoner.publish(cmd)
        _wait_for(lambda: states and states[-1].tick >= RAMP_TICKS + len(hostile))
        assert states[-1].refused_commands == len(hostile)
        n_before = len(states)
        poisoner.pretend_death()  # the planner is gone: the plant must brake and hold
        _wait_for(lambda: len(states) > n_before + 150)
    finally:
        poisoner.control(m.ControlAction.STOP)
        service.join(timeout=10.0)
        sub.undeclare()
        poisoner.close()
    assert not service.is_alive()
    q_meas = np.array([s.q for s in states])
    qd_meas = np.array([s.qd for s in states])
    assert np.all((q_meas >= limits.q_min) & (q_meas <= limits.q_max))
    assert np.all(np.abs(qd_meas) <= limits.qd_max)
    assert q_meas[:, JOINT].max() < q[JOINT] + 0.5 * qd[JOINT] ** 2 / limits.qdd_max[JOINT] + 0.01
    held = q_meas[-50:]
    assert np.all(np.abs(qd_meas[-50:]) < 1e-3)  # at rest
    assert np.ptp(held, axis=0).max() < 1e-4  # and holding position
    assert held[-1, JOINT] > q0[JOINT] + 0.5 * (q[JOINT] - q0[JOINT])  # where it was, not home
