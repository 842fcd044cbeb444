"""True airspeed from calibrated airspeed: the ISA's tabulated layer values, and JSBSim's own
airspeeds (its standard atmosphere, still air) from sea level to 60,000 ft, sub- and
supersonic."""

from __future__ import annotations

import pytest

from app.constants import FT, KT
from app.flight import atmosphere
from app.flight.model import FlightModel

# Standard atmosphere layer bases at geopotential altitudes (ICAO Doc 7488, US 1976): K, Pa
ISA = [(0.0, 288.15, 101325.0), (11000.0, 216.65, 22632.06), (20000.0, 216.65, 5474.889),
       (32000.0, 228.65, 868.0187), (47000.0, 270.65, 110.9063)]  # fmt: skip


@pytest.mark.parametrize(("geopotential_m", "kelvin", "pascal"), ISA)
def test_layer_bases_are_the_tabulated_isa(geopotential_m, kelvin, pascal) -> None:
    r = atmosphere.EARTH_RADIUS_M
    geometric = r * geopotential_m / (r - geopotential_m)
    t, p = atmosphere.temperature_pressure(geometric)
    assert t == pytest.approx(kelvin, abs=1e-6)
    assert p == pytest.approx(pascal, rel=1e-5)


def test_at_sea_level_calibrated_is_true_airspeed() -> None:
    for v in (10.0, 150.0, 340.0, 500.0):  # sub- and supersonic
        assert atmosphere.true_airspeed(v, 0.0) == pytest.approx(v, rel=1e-12)


def test_true_airspeed_matches_jsbsim() -> None:
    model = FlightModel("T38", 10000.0, 350.0, 0.0, 0.004)
    fdm = model.fdm
    worst = 0.0
    for altitude_ft in (0.0, 10000.0, 30000.0, 45000.0, 60000.0):
        for kt in (150.0, 350.0, 550.0, 700.0, 900.0):
            fdm["ic/h-sl-ft"], fdm["ic/vc-kts"] = altitude_ft, kt
            fdm.run_ic()
            mine = atmosphere.true_airspeed(
                fdm["velocities/vc-kts"] * KT, fdm["position/h-sl-ft"] * FT
            )
            vt = fdm["velocities/vt-fps"] * FT
            worst = max(worst, abs(mine - vt) / vt)
    assert fdm["velocities/mach"] > 4.0  # the grid went well past Mach 1
    assert worst < 1e-5, worst
