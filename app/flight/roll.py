"""The roll axis of the JSBSim model, for the figure kinds: aileron by inversion, and the roll a
reference may ask for.

The model's roll moment (T38.xml: C_lδa per aileron command, C_lp roll damping, the inertia,
wing area and span from JSBSim), with the cross terms left out,

    I_xx ṗ = q̄ S b (C_lδa δ_a + C_lp p b / (2V)),

is inverted for the aileron that gives the roll acceleration a figure asks for,

    ṗ_c = ρ̈_r + k_d (ρ̇_r − p) + k_p e,    δ_a = (I_xx ṗ_c / (q̄ S b) − C_lp p b / (2V)) / C_lδa,

with e the roll angle still to go about the nose and ρ̇_r, ρ̈_r the rate and acceleration of the
reference it follows (a second-order error law, ω² = k_p, 2ζω = k_d, the same at every speed).
A reference never asks more than the share `roll_authority` of the aileron's reach at this
speed: acceleration k q̄ S b C_lδa / I_xx, steady rate k (C_lδa / −C_lp) 2V / b; so the rolls
slow down where the jet is slow (over the top of a loop) instead of overshooting.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.flight.config import AircraftFile
from app.flight.model import Airframe, FlightState

_QBAR_MIN_PA = 1.0


@dataclass(frozen=True)
class RollAim:
    """What a figure element asks of the aileron: the roll angle still to go about the nose,
    and the roll rate and acceleration of the reference it follows."""

    error_rad: float
    rate_rad_s: float = 0.0
    accel_rad_s2: float = 0.0


class RollModel:
    """The roll law and roll limits of `aircraft` (coefficients, gains) on `airframe`."""

    def __init__(self, aircraft: AircraftFile, airframe: Airframe):
        self.clp, self.clda = aircraft.roll_damping_clp, aircraft.roll_control_clda
        self.authority = aircraft.roll_authority
        self.kp, self.kd = aircraft.autopilot.roll_attitude_kp, aircraft.autopilot.roll_attitude_kd
        self.ixx = airframe.roll_inertia_kg_m2
        self.sb = airframe.wing_area_m2 * airframe.wing_span_m
        self.span = airframe.wing_span_m

    def aileron(self, aim: RollAim, state: FlightState) -> float:
        """Aileron command (-1..1) that closes `aim`."""
        p = state.pqr_frd[0]
        accel = aim.accel_rad_s2 + self.kd * (aim.rate_rad_s - p) + self.kp * aim.error_rad
        damping = self.clp * self.span / (2.0 * state.airspeed_mps) * p
        aileron = self.ixx * accel / (max(state.qbar_pa, _QBAR_MIN_PA) * self.sb) - damping
        return max(-1.0, min(1.0, aileron / self.clda))

    def accel_max(self, state: FlightState) -> float:
        """Roll acceleration a reference may ask for at this dynamic pressure, rad/s²."""
        return self.authority * max(state.qbar_pa, _QBAR_MIN_PA) * self.sb * self.clda / self.ixx

    def rate_max(self, state: FlightState) -> float:
        """Steady roll rate a reference may ask for at this airspeed, rad/s."""
        return self.authority * self.clda / -self.clp * 2.0 * state.airspeed_mps / self.span
