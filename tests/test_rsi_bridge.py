"""The bridge's per-cycle decision, against the emulator's model in the same loop (no socket):
approach, following, late commands, the stop flag, a restart, 'refuse'."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant.rsi.bridge import BridgeCore, Phase
from app.plant.rsi.config import RsiConfig
from app.plant.rsi.emulator import EmulatedController
from app.plant.rsi.protocol import Rob, Sen
from app.plant.trajectory import CosineTrajectory, planner_commands, trapezoid_speeds
from app.robot import load_robot

DT = 0.004
ROBOT = load_robot()
LIMITS = ROBOT.limits


def _loop(core: BridgeCore, controller: EmulatedController, cycles: int, commands=None):
    """Run `cycles` cycles; `commands(k)` gives the k-th command or None (late). Returns the
    commanded positions (model units) of every cycle."""
    out = []
    for k in range(cycles):
        if commands is not None and (q := commands(k)) is not None:
            core.command(q)
        rob = Rob(ipoc=controller.ipoc, axes=controller.axes.copy(), delay=controller.delay)
        correction, stop = core.cycle(rob)
        if core.phase is Phase.PLANNING:
            core.plan()  # the link calls it from a thread of its own
        controller.answer(Sen(ipoc=rob.ipoc, correction=correction, stop=stop))
        out.append(core.joints.to_model(controller.commanded))
        if controller.status != "running":
            break
    return np.array(out)


def _within_limits(qs: np.ndarray, q0: np.ndarray, share: float = 1.0) -> None:
    assert np.all(qs >= LIMITS.q_min - 1e-9) and np.all(qs <= LIMITS.q_max + 1e-9)
    v = np.diff(qs, axis=0, prepend=[q0]) / DT
    assert np.all(np.abs(v) <= share * LIMITS.qd_max * (1 + 1e-6))
    a = np.diff(v, axis=0, prepend=[np.zeros(7)]) / DT
    assert np.all(np.abs(a) <= share * LIMITS.qdd_max * (1 + 1e-6))


def test_approach_moves_to_the_start_pose_at_a_tenth_of_the_limits() -> None:
    core = BridgeCore(ROBOT, RsiConfig(), DT, ROBOT.q_home)
    q_stand = ROBOT.q_home + np.array([0.3, 0.2, 0.1, -0.1, 0.3, 0.2, -0.5])
    controller = EmulatedController(core.joints.to_kuka(q_stand))
    qs = _loop(core, controller, 8000)
    assert core.phase is Phase.READY
    _within_limits(qs, q_stand, share=0.1)
    np.testing.assert_allclose(qs[-1], ROBOT.q_home, atol=1e-9)
    np.testing.assert_allclose(controller.axes, core.joints.to_kuka(ROBOT.q_home), atol=1e-3)


def test_refuse_fails_with_the_axes_and_their_differences() -> None:
    core = BridgeCore(ROBOT, RsiConfig(approach="refuse"), DT, ROBOT.q_home)
    q_stand = ROBOT.q_home + np.array([0.0005, 0.0, np.radians(0.6), 0, 0, 0, 0])
    controller = EmulatedController(core.joints.to_kuka(q_stand))
    qs = _loop(core, controller, 10)
    assert core.phase is Phase.FAILED and controller.status == "stopped"
    assert "A2 +0.600" in core.failure and "E1" not in core.failure and "\n" not in core.failure
    np.testing.assert_allclose(qs[-1], q_stand)  # it never moved


def test_refuse_within_tolerance_starts() -> None:
    core = BridgeCore(ROBOT, RsiConfig(approach="refuse"), DT, ROBOT.q_home)
    q_stand = ROBOT.q_home + np.array([0.0009, np.radians(0.4), 0, 0, 0, 0, 0])
    _loop(core, EmulatedController(core.joints.to_kuka(q_stand)), 10)
    assert core.phase is Phase.READY


def test_following_then_late_commands_then_stop() -> None:
    core = BridgeCore(ROBOT, RsiConfig(), DT, ROBOT.q_home)
    controller = EmulatedController(core.joints.to_kuka(ROBOT.q_home))
    amplitude = 0.1 * np.array([1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0])
    trajectory = CosineTrajectory(ROBOT.q_home, amplitude, np.full(7, 2.0))
    late = set(range(300, 305)) | {500}

    def commands(k: int):
        return None if k in late or k >= 700 else trajectory.sample((k + 1) * DT)[0]

    _loop(core, controller, 3)  # the first cycle, the plan, a one-cycle approach: at the start
    assert core.phase is Phase.READY  # pose, where the run begins and the commands come
    qs = _loop(core, controller, 700, commands)
    # the playout buffer of one command covers the first late one of the five in a row
    assert core.phase is Phase.FOLLOWING and core.repeated == len(late) - 1 and not core.skipped
    assert not core.failure
    # cycle k follows command k − 1 (one cycle of playout), i.e. q((k)·ΔT)
    np.testing.assert_allclose(qs[299], trajectory.sample(299 * DT)[0], atol=1e-12)
    core.stop()
    qs = np.concatenate([qs, _loop(core, controller, 2000)])
    _within_limits(qs, ROBOT.q_home)
    assert core.phase is Phase.STOPPED and controller.status == "stopped"
    assert np.all(np.abs(np.diff(qs[-2:], axis=0)) < 1e-12)  # at rest when the flag went up


def test_late_commands_continue_the_motion_then_stop_the_run() -> None:
    core = BridgeCore(ROBOT, RsiConfig(), DT, ROBOT.q_home, late_cycles=6)
    controller = EmulatedController(core.joints.to_kuka(ROBOT.q_home))
    _loop(core, controller, 3)
    speed = 0.3 * LIMITS.qd_max
    speeds = trapezoid_speeds(speed, 0.9 * LIMITS.qdd_max, DT, cruise_ticks=500)[:300]
    q, _, _ = planner_commands(ROBOT.q_home, speeds, DT)
    qs = _loop(core, controller, 300, lambda k: q[k])
    # on the commands (one cycle behind): moving at `speed` when they stop
    np.testing.assert_allclose(np.diff(qs[-3:], axis=0) / DT, [speed, speed], rtol=1e-9)
    qs2 = _loop(core, controller, 7)  # the buffered command, then six cycles without one: the
    np.testing.assert_allclose(np.diff(qs2, axis=0) / DT, np.tile(speed, (6, 1)), rtol=1e-9)
    assert core.repeated == 6 and not core.failure
    qs3 = _loop(core, controller, 2000)  # motion continues; the seventh: brake to rest, the stop
    assert "no command from the planner for 7 controller cycles" in core.failure  # flag, fail
    assert core.phase is Phase.STOPPED and controller.status == "stopped"
    _within_limits(np.concatenate([qs, qs2, qs3]), ROBOT.q_home)


def test_a_restart_answers_zero_with_the_stop_flag_and_fails() -> None:
    core = BridgeCore(ROBOT, RsiConfig(), DT, ROBOT.q_home)
    controller = EmulatedController(core.joints.to_kuka(ROBOT.q_home))
    _loop(core, controller, 5)
    controller.restart()
    _loop(core, controller, 1)
    assert core.phase is Phase.FAILED and core.restarts == 1 and "restarted" in core.failure
    np.testing.assert_allclose(controller.correction, 0.0)
    assert controller.status == "stopped"


@pytest.mark.parametrize("wild", [np.nan, 1e6])
def test_wild_commands_never_leave_the_limits_or_the_axiscorr_window(wild: float) -> None:
    config = RsiConfig(axiscorr_lower=(-100.0, -5.0, -5, -5, -5, -5, -5),
                       axiscorr_upper=(100.0, 5.0, 5, 5, 5, 5, 5))  # fmt: skip
    core = BridgeCore(ROBOT, config, DT, ROBOT.q_home)
    controller = EmulatedController(core.joints.to_kuka(ROBOT.q_home))
    rng = np.random.default_rng(0)

    def commands(k: int):
        q = ROBOT.q_home + rng.uniform(-3.0, 3.0, 7)
        q[k % 7] = wild
        return q

    qs = _loop(core, controller, 1500, commands)
    assert core.phase is Phase.FOLLOWING
    _within_limits(qs, ROBOT.q_home)
    correction = core.joints.to_kuka(qs) - controller.start
    assert np.all(correction >= np.array(config.axiscorr_lower) - 1e-6)
    assert np.all(correction <= np.array(config.axiscorr_upper) + 1e-6)
    assert core.limited > 0
