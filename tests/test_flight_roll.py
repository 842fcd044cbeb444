"""The figure kinds' roll law on the real JSBSim T-38: the inversion gives the roll acceleration
asked for, the reference's limits scale with speed, the slew stops on its targets."""

from __future__ import annotations

import math

import pytest

from app.flight.config import load_aircraft
from app.flight.figures import Slew
from app.flight.model import Controls, FlightModel
from app.flight.roll import RollAim, RollModel
from app.scenario import AIRCRAFT_DIR

AIRCRAFT = load_aircraft("t38", AIRCRAFT_DIR)


def trimmed(airspeed_kt: float) -> tuple[FlightModel, RollModel]:
    model = FlightModel("T38", 10000, airspeed_kt, 0.0, 0.004, tuple(AIRCRAFT.aileron_moments))
    return model, RollModel(AIRCRAFT, model.airframe)


@pytest.mark.parametrize("airspeed_kt", [250.0, 350.0])  # below Mach 0.6 (T38.xml's roll feel)
@pytest.mark.parametrize("accel", [-2.0, 3.0])
def test_inversion_gives_the_roll_acceleration_asked_for(airspeed_kt: float, accel: float):
    model, roll = trimmed(airspeed_kt)
    fdm, state = model.fdm, model.state
    elevator = fdm["fcs/elevator-cmd-norm"]
    aileron = roll.aileron(RollAim(0.0, 0.0, accel), state)
    for _ in range(25):  # 0.1 s: past the aileron's actuator, p still small
        aileron = roll.aileron(RollAim(0.0, state.pqr_frd[0], accel), state)
        state = model.step(Controls(elevator, aileron, 0.0, model.trim_throttle))
    assert fdm["accelerations/pdot-rad_sec2"] == pytest.approx(accel, rel=0.1)


def test_the_reference_asks_less_where_the_jet_is_slow():
    slow_model, slow = trimmed(220.0)
    fast_model, fast = trimmed(450.0)
    assert slow.accel_max(slow_model.state) < 0.5 * fast.accel_max(fast_model.state)
    assert slow.rate_max(slow_model.state) < fast.rate_max(fast_model.state)
    # at most the steady rate of roll_rate_share aileron: ≈ 190°/s at 350 kt
    mid_model, mid = trimmed(350.0)
    assert 150.0 < math.degrees(mid.rate_max(mid_model.state)) < 230.0


def test_slew_stops_on_its_target_within_rate_and_acceleration():
    slew, dt = Slew(0.004), 0.004
    rates, accels, steps = [], [], 0
    while not slew.toward(math.pi / 2, 2.0, 5.0):
        rates.append(slew.rate_now)
        accels.append(slew.accel_now)
        steps += 1
        assert steps < 2000
    assert slew.angle == math.pi / 2 and slew.rate_now == 0.0
    assert max(rates) <= 2.0 + 1e-12 and max(map(abs, accels)) <= 5.0 + 1e-9
    # near time-optimal: 0.4 s up to 2 rad/s, 0.4 s back down, the rest at 2 rad/s
    assert steps * dt == pytest.approx(0.8 + (math.pi / 2 - 0.8) / 2.0, abs=0.05)
