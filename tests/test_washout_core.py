"""The washout step: the issue's acceptance cases, with numbers (paper section V, Figs. 7–8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.constants import G0
from app.flight.cue import quaternion_la
from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.core import Washout, WashoutOutput

DT = 0.004
NEUTRAL = np.array([2.0, 0.0, 1.6])


def _fly(cue, seconds: float, **config) -> list[tuple[float, WashoutOutput, tuple]]:
    """Run the washout on cue(t) -> (f_A, euler, euler_rate); q_LA follows from the angles.

    The angles are the aircraft's (roll right wing down, pitch nose up, heading clockwise), as the
    flight service sends them; q_LA is built from them the way the flight service builds it."""
    washout = Washout(WashoutConfig(**config), DT, NEUTRAL)
    out = []
    for k in range(int(round(seconds / DT))):
        t = k * DT
        f_A, euler, rates = cue(t)
        out.append(
            (
                t,
                washout.step(f_A, (0.0, 0.0, 0.0), quaternion_la(*euler), euler, rates),
                euler,
            )
        )
    return out


def _roll_deg(q) -> float:
    w, x, y, z = q
    return math.degrees(math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))


def _tilt_deg(q) -> float:
    """Angle between H's z axis and W's z axis."""
    return math.degrees(math.acos(max(-1.0, min(1.0, quat.rotate(q, (0.0, 0.0, 1.0))[2]))))


def _aircraft_roll(rate: float, roll_time_s: float):
    """Straight 1 g flight (a = 0) rolling at `rate` rad/s for roll_time_s, then holding."""

    def cue(t: float):
        phi = rate * min(t, roll_time_s)
        g_A = quat.rotate(quat.conjugate(tuple(quaternion_la(phi, 0.0, 0.0))), (0.0, 0.0, -G0))
        return tuple(-g for g in g_A), (phi, 0.0, 0.0), (rate if t < roll_time_s else 0.0, 0, 0)

    return cue


def _push_over(t: float):
    """Dive entry: f_z from +1 g to −1 g in 0.5 s, no roll; pitches down at 0.5 rad/s for 1 s."""
    return (
        (0.0, 0.0, G0 * (1.0 - 2.0 * min(t / 0.5, 1.0))),
        (0.0, -0.5 * min(t, 1.0), 0.0),
        (
            0.0,
            -0.5 if t < 1.0 else 0.0,
            0.0,
        ),
    )


def test_level_flight_stays_at_neutral_and_upright() -> None:
    out = _fly(lambda t: ((0.0, 0.0, G0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 5.0)
    for _, o, _ in out:
        np.testing.assert_allclose(o.p_WH, NEUTRAL, atol=1e-12)
        np.testing.assert_allclose(o.q_WH, [1.0, 0.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(o.f_H, [0.0, 0.0, G0], atol=1e-9)
        assert np.all(o.v_WH == 0.0) and np.all(o.omega_WH == 0.0)


def test_paper_sign_is_converted_once() -> None:
    """Ours is f = a − g: level flight is +9.81 up. Fed the paper's sign (−9.81) with an upright
    aircraft it is a −1 g push; without compensation the cell must turn over."""
    ours = _fly(
        lambda t: ((0.0, 0.0, G0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
        4.0,
        negative_g_compensation=False,
    )
    paper = _fly(
        lambda t: ((0.0, 0.0, -G0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
        4.0,
        negative_g_compensation=False,
    )
    assert _tilt_deg(ours[-1][1].q_WH) == 0.0
    assert _tilt_deg(paper[-1][1].q_WH) == pytest.approx(180.0, abs=1e-6)


def test_sustained_lateral_force_is_felt_as_gravity_in_its_direction() -> None:
    f_A = np.array([0.0, 0.3 * G0, G0])
    out = _fly(lambda t: (f_A, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 12.0)
    o = out[-1][1]
    felt = np.array(quat.rotate(quat.conjugate(o.q_WH), (0.0, 0.0, 1.0)))
    error = math.degrees(math.acos(np.dot(felt, f_A / np.linalg.norm(f_A))))
    assert error < 1.0, f"felt gravity {error:.2f}° off the aircraft's specific force"
    f_error = math.degrees(
        math.acos(np.dot(o.f_H, f_A) / np.linalg.norm(o.f_H) / np.linalg.norm(f_A))
    )
    assert f_error < 1.0, f"f_H {o.f_H} is {f_error:.2f}° off {f_A}"
    assert _roll_deg(o.q_WH) == pytest.approx(math.degrees(math.atan(0.3)), abs=1.0)
    assert np.linalg.norm(o.p_WH - NEUTRAL) < 0.01, "the position must wash back"
    assert max(np.linalg.norm(x.p_WH - NEUTRAL) for _, x, _ in out) > 0.05, "no onset cue"


def test_inverted_flight_turns_the_cell_over() -> None:
    inverted = (math.pi, 0.0, 0.0)
    out = _fly(lambda t: ((0.0, 0.0, -G0), inverted, (0.0, 0.0, 0.0)), 4.0)
    assert _tilt_deg(out[-1][1].q_WH) > 179.0
    assert abs(_roll_deg(out[-1][1].q_WH)) > 179.0
    # a real roll into inverted (Fig. 8): low-passed tilt and high-passed rotation together
    out = _fly(_aircraft_roll(math.pi, 1.0), 4.0)
    error = [
        abs((_roll_deg(o.q_WH) - math.degrees(e[0]) + 180.0) % 360.0 - 180.0) for _, o, e in out
    ]
    assert max(error) < 20.0, f"cell roll lags the aircraft by up to {max(error):.1f}°"
    assert _tilt_deg(out[-1][1].q_WH) > 179.0


@pytest.mark.parametrize(("compensation", "bound"), [(True, 10.0), (False, 90.0)])
def test_push_over_rolls_the_cell_only_without_compensation(compensation, bound) -> None:
    out = _fly(_push_over, 4.0, negative_g_compensation=compensation)
    max_roll = max(abs(_roll_deg(o.q_WH)) for _, o, _ in out)
    if compensation:
        assert max_roll < bound, f"compensated: roll {max_roll:.1f}°"
    else:
        assert max_roll > bound, f"uncompensated: roll only {max_roll:.1f}°"


def test_roll_through_360_degrees_is_continuous() -> None:
    out = _fly(_aircraft_roll(math.pi, 2.0), 8.0)
    qs = np.array([o.q_WH for _, o, _ in out])
    assert np.min(np.sum(qs[1:] * qs[:-1], axis=1)) > math.cos(math.radians(1.5) / 2)
    assert max(abs(_roll_deg(q)) for q in qs) > 179.0, "the cell must pass through inverted"
    assert _tilt_deg(qs[-1]) < 0.1


def test_outputs_are_consistent_with_the_pose() -> None:
    out = _fly(_aircraft_roll(1.0, 1.5), 3.0)
    p = np.array([o.p_WH for _, o, _ in out])
    v = np.array([o.v_WH for _, o, _ in out])
    np.testing.assert_allclose(np.gradient(p, DT, axis=0)[3:-3], v[3:-3], atol=5e-3)
    for (_, a, _), (_, b, _) in zip(out[:-1], out[1:], strict=True):
        dq = quat.exp(b.omega_WH * DT)
        assert quat.angle_between(quat.multiply(dq, a.q_WH), b.q_WH) < 1e-9


def test_reset_returns_to_rest_and_bad_arguments_are_refused() -> None:
    washout = Washout(WashoutConfig(), DT, NEUTRAL)
    first = washout.step((1.0, 2.0, 3.0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0), (0.3, 0, 0))
    for _ in range(100):
        washout.step((1.0, 2.0, 3.0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0), (0.3, 0, 0))
    washout.reset()
    again = washout.step((1.0, 2.0, 3.0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0), (0.3, 0, 0))
    for name in ("p_WH", "q_WH", "v_WH", "omega_WH", "f_H"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    with pytest.raises(ValueError, match="dt = 0"):
        Washout(WashoutConfig(), 0.0, NEUTRAL)
    with pytest.raises(ValueError, match="neutral_p_WH"):
        Washout(WashoutConfig(), DT, np.array([0.0, math.nan, 1.0]))


@pytest.mark.parametrize(("axis", "index"), [("pitch up", 1), ("yaw right", 2)])
def test_pitch_and_yaw_turn_the_cell_the_way_the_aircraft_turns(axis: str, index: int) -> None:
    """A rate step of the aircraft's pitch (nose up) or heading (to the right): after 0.1 s the
    cell's reference has turned about the same axis of W as the aircraft about L, with the same
    sign (nose up and yaw right are turns about −y and −z in the FLU/z-up frames)."""
    rate = 0.2  # rad/s

    def cue(t: float):
        euler = [0.0, 0.0, 0.0]
        rates = [0.0, 0.0, 0.0]
        euler[index], rates[index] = rate * t, rate
        return (0.0, 0.0, G0), tuple(euler), tuple(rates)

    t, out, euler = _fly(cue, 0.1)[-1]
    q_LA = quaternion_la(*euler)
    component = index + 1  # [w, x, y, z]: y for pitch, z for yaw
    assert q_LA[component] < -0.005, (axis, q_LA)
    assert out.q_WH[component] < -0.005, (axis, out.q_WH, "the cell turns the other way")
    assert out.q_WH[component] == pytest.approx(q_LA[component], rel=0.25), (axis, out.q_WH, q_LA)
