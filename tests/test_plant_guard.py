"""Command guard: every limit refuses just beyond it and accepts at it; refusals are counted."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant.guard import CommandGuard
from app.robot import load_robot

DT = 0.004
TOL = 1e-6


@pytest.fixture()
def setup():
    limits = load_robot().limits
    q = 0.5 * (limits.q_min + limits.q_max)
    return CommandGuard(limits, DT, TOL), limits, q


def test_a_command_at_every_limit_is_accepted(setup) -> None:
    guard, limits, q = setup
    assert guard.accept(limits.q_max, limits.qd_max, -limits.qdd_max, limits.q_max)
    # at the speed limit the reference moves q̇_max·ΔT a tick, to q − ΔT·q̇/2 (eq. 11)
    assert guard.accept(q + 1.5 * limits.qd_max * DT, limits.qd_max, limits.qdd_max, q)
    assert guard.accept(q - 1.5 * limits.qd_max * DT, -limits.qd_max, -limits.qdd_max, q)
    assert guard.refused == 0


def test_the_step_is_taken_to_the_half_tick_delayed_command(setup) -> None:
    guard, limits, q = setup
    # a step of q̇_max·ΔT at q̇ = −q̇_max puts the reference 1.5·q̇_max·ΔT away
    assert not guard.accept(q + limits.qd_max * DT, -limits.qd_max, np.zeros(7), q)
    assert guard.refused == 1


@pytest.mark.parametrize("row", ["q", "qd", "qdd", "step", "step at speed"])
@pytest.mark.parametrize("joint", [0, 3, 6])
def test_just_beyond_a_limit_is_refused(setup, row: str, joint: int) -> None:
    guard, limits, q = setup
    cmd = {"q": q.copy(), "qd": np.zeros(7), "qdd": np.zeros(7)}
    over = 1.0 + 10 * TOL
    if row == "q":
        cmd["q"][joint] = limits.q_max[joint] + 10 * TOL * (limits.q_max - limits.q_min)[joint]
        q_track = cmd["q"]
    elif row == "step":
        cmd["q"][joint] += over * limits.qd_max[joint] * DT
        q_track = q
    elif row == "step at speed":
        cmd["qd"][joint] = limits.qd_max[joint]
        cmd["q"][joint] += (0.5 + over) * limits.qd_max[joint] * DT
        q_track = q
    else:
        cmd[row][joint] = -over * getattr(limits, f"{row}_max")[joint]
        q_track = q
    assert not guard.accept(cmd["q"], cmd["qd"], cmd["qdd"], q_track)
    assert guard.refused == 1


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_is_refused(setup, bad: float) -> None:
    guard, _, q = setup
    qdd = np.zeros(7)
    qdd[2] = bad
    assert not guard.accept(q, np.zeros(7), qdd, q)
    assert not guard.accept(np.zeros(3), np.zeros(3), np.zeros(3), q)  # wrong shape
    assert guard.refused == 2


def test_a_command_the_reference_can_only_rejoin_with_a_jerk_is_refused() -> None:
    """After a hold the reference is at rest while the planner's trajectory went on: a command
    moving on at speed needs a re-join acceleration far beyond q̈_max, and is refused; the same
    command is accepted from the reference state that the consistent stream would have."""
    limits = load_robot().limits
    guard = CommandGuard(limits, DT, 1e-6)
    q_track = (limits.q_min + limits.q_max) / 2
    qd = 0.5 * limits.qd_max
    q = q_track + DT * qd + 0.5 * DT * qd  # one tick on at constant speed, from a moving reference
    assert guard.accept(q, qd, np.zeros(7), q_track, qd)
    assert not guard.accept(q, qd, np.zeros(7), q_track, np.zeros(7))  # reference at rest
    assert guard.refused == 1
