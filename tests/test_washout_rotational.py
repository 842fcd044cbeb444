"""Rotational channel (eqs. 49–52 generalised): onset and draw-back, the paper's crossover, body
axes, the false-tilt bound, continuity, the way that unwinds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.constants import G0
from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.rotational import FULL_DRAW_MPS2, RotationalChannel

DT = 0.004
UPRIGHT = quat.IDENTITY
INVERTED = (0.0, 1.0, 0.0, 0.0)  # half a roll


def _run(channel, omega_A, q_lp, seconds: float, strength: float = 1.0) -> list:
    return [channel.step(omega_A, q_lp, strength) for _ in range(round(seconds / DT))]


def test_a_roll_onset_rolls_the_cell_and_is_drawn_back() -> None:
    """Small angles: θ = p/(s + ω_HP) for a rate step p, the paper's ∫ HP(p) dt."""
    channel = RotationalChannel(WashoutConfig(), DT)
    p = 0.2
    onset = _run(channel, (p, 0.0, 0.0), UPRIGHT, 0.4)
    expected = p / 1.5 * (1.0 - math.exp(-1.5 * 0.4))
    assert quat.log(onset[-1])[0] == pytest.approx(expected, rel=0.02)
    assert abs(quat.log(onset[-1])[1]) < 1e-12 and abs(quat.log(onset[-1])[2]) < 1e-12
    back = _run(channel, (0.0, 0.0, 0.0), UPRIGHT, 10.0)
    assert quat.angle_between(back[-1], UPRIGHT) < 1e-5, "drawn back when the rate ends"


def test_the_steady_pitch_of_a_loop_builds_no_more_than_q_over_omega_hp() -> None:
    """The specific force of a loop stays seat-ward (target upright) while the aircraft pitches
    on at q: the cell's pitch settles at q/ω_HP and returns when the pull ends."""
    channel = RotationalChannel(WashoutConfig(), DT)
    q_rate = -0.3  # pitch up: about −y in FLU
    held = _run(channel, (0.0, q_rate, 0.0), UPRIGHT, 20.0)
    # q/ω_HP less the third-order term of 2 tan(θ/2) and the rate sigmoid's loss, ≈ 1 %
    assert quat.log(held[-1])[1] == pytest.approx(q_rate / 1.5, rel=0.02)
    assert max(quat.angle_between(q, UPRIGHT) for q in held) <= abs(q_rate) / 1.5 + 1e-9
    assert quat.angle_between(_run(channel, (0, 0, 0), UPRIGHT, 10.0)[-1], UPRIGHT) < 1e-5


def test_the_target_is_reached_at_the_crossover() -> None:
    """No rotation, a 0.2 rad tilt target: first order at ω_HP (the paper's tilt low-pass)."""
    channel = RotationalChannel(WashoutConfig(), DT)
    target = quat.from_axis_angle((1.0, 0.0, 0.0), 0.2)
    q = _run(channel, (0.0, 0.0, 0.0), target, 1.0)[-1]
    assert quat.angle_between(q, UPRIGHT) == pytest.approx(0.2 * (1 - math.exp(-1.5)), rel=0.01)


def test_rates_turn_the_cell_about_its_own_axes() -> None:
    """A roll rate of a cell pitched 60° nose down turns it about its own (pitched) x axis."""
    pitched = quat.from_axis_angle((0.0, 1.0, 0.0), math.radians(60.0))
    channel = RotationalChannel(WashoutConfig(), DT)
    channel.reset(pitched)
    q = channel.step((1.0, 0.0, 0.0), pitched, 1.0)
    axis = np.array(quat.log(quat.multiply(q, quat.conjugate(pitched))))
    nose = np.array(quat.rotate(pitched, (1.0, 0.0, 0.0)))
    np.testing.assert_allclose(axis / np.linalg.norm(axis), nose, atol=1e-9)


@pytest.mark.parametrize("bound_deg", [30.0, 60.0])
def test_a_rotation_the_specific_force_contradicts_stops_at_the_bound(bound_deg) -> None:
    """A fast roll under a seat-ward force (the target stays upright) turns the felt vertical no
    further than max_false_tilt_deg from the target's; rolling back is never held up."""
    channel = RotationalChannel(WashoutConfig(max_false_tilt_deg=bound_deg), DT)
    qs = _run(channel, (4.0, 0.0, 0.0), UPRIGHT, 1.0)
    tilt = [math.degrees(math.acos(quat.felt_vertical(q)[2])) for q in qs]
    assert max(tilt) == pytest.approx(bound_deg, abs=0.5)
    back = _run(channel, (-4.0, 0.0, 0.0), UPRIGHT, 0.05)
    assert math.degrees(math.acos(quat.felt_vertical(back[-1])[2])) < bound_deg - 5.0


def test_the_orientation_never_jumps_when_the_target_flips() -> None:
    """The target turns upside down in one tick (a force along the seat axis changing sign):
    the cell follows at most at the draw-back limit, and reaches it."""
    config = WashoutConfig()
    channel = RotationalChannel(config, DT)
    previous = UPRIGHT
    qs = _run(channel, (0.0, 0.0, 0.0), INVERTED, 5.0)
    for q in qs:
        assert quat.angle_between(q, previous) <= config.tilt_rate_limit_rad_s * DT + 1e-12
        previous = q
    assert quat.angle_between(qs[-1], INVERTED) < 2e-3
    assert quat.angle_between(qs[80], UPRIGHT) > math.pi / 2, "past the knife edge in 0.32 s"


def test_a_weak_target_draws_in_proportion_below_three_mps2() -> None:
    """The draw-back rate is full for a force of 3 m/s² (0.31 g) and more, proportional below."""
    channel = RotationalChannel(WashoutConfig(), DT)
    target = quat.from_axis_angle((1.0, 0.0, 0.0), 0.2)
    strong = _run(channel, (0.0, 0.0, 0.0), target, 0.2, strength=0.31)[-1]
    channel.reset()
    weak = _run(channel, (0.0, 0.0, 0.0), target, 0.2, strength=0.1)[-1]
    share = 0.1 * G0 / FULL_DRAW_MPS2
    assert quat.angle_between(strong, UPRIGHT) == pytest.approx(0.2 * -math.expm1(-0.3), rel=0.01)
    assert quat.angle_between(weak, UPRIGHT) == pytest.approx(
        0.2 * -math.expm1(-0.3 * share), rel=0.01
    )
    channel.reset()
    assert _run(channel, (0.0, 0.0, 0.0), target, 1.0, strength=0.0)[-1] == UPRIGHT


def test_a_far_target_is_approached_the_way_that_unwinds() -> None:
    """A cell rolled 170° to the right with the target upright goes back the way it came, not
    on over the top (a full turn would wind the robot's wrist to its stops)."""
    channel = RotationalChannel(WashoutConfig(), DT)
    _run(channel, (2.0, 0.0, 0.0), INVERTED, math.pi / 2.0)  # roll right into inverted flight
    _run(channel, (0.0, 0.0, 0.0), INVERTED, 5.0)  # and hold it
    assert channel.fold.bank == pytest.approx(math.pi, abs=0.01)
    banks = []
    for _ in range(round(5.0 / DT)):
        channel.step((0.0, 0.0, 0.0), UPRIGHT, 1.0)
        banks.append(channel.fold.bank)
    assert banks[-1] == pytest.approx(0.0, abs=2e-3)
    assert max(banks) <= math.pi + 0.05, "it must not roll on past upside down"
