"""The roll axis of the JSBSim model, for the figure kinds: aileron by inversion, and the roll a
reference may ask for.

The model's rolling moment, the ailerons' part C_lδa δ_a q̄ S b (T38.xml: C_lδa per aileron
command, one value rolling right and one left; inertia, wing area and span from JSBSim) and the
rest L_0 as JSBSim computed it last step (roll damping, dihedral with sideslip, rudder; the
cross-inertia terms left out; T38.xml's aileron gain, 1 up to Mach 0.6 and 0.9 at Mach 0.8, is
not modelled),

    I_xx ṗ = q̄ S b C_lδa δ_a + L_0,

is inverted for the aileron that gives the roll acceleration a figure asks for,

    ṗ_c = ρ̈_r + k_d (ρ̇_r − p) + k_p e,    δ_a = (I_xx ṗ_c − L_0) / (q̄ S b C_lδa),

with e the roll angle still to go about the nose and ρ̇_r, ρ̈_r the rate and acceleration of the
reference it follows (a second-order error law, ω² = k_p, 2ζω = k_d, the same at every speed).
A reference never asks more than shares of what full aileron gives at this speed: roll rate
k_r (C_lδa / −C_lp) 2V / b (the steady rate at aileron k_r) and roll acceleration
k_a q̄ S b C_lδa / I_xx (aileron k_a on top of that), k_r + k_a below the aileron's reach; so the
rolls slow down where the jet is slow (over the top of a loop) instead of overshooting.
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
        self.clp = aircraft.roll_damping_clp
        self.clda_right, self.clda_left = aircraft.roll_control_clda
        self.clda = min(aircraft.roll_control_clda)
        """The weaker direction's C_lδa, for the limits of a reference."""
        self.rate_share, self.accel_share = aircraft.roll_rate_share, aircraft.roll_accel_share
        self.kp, self.kd = aircraft.autopilot.roll_attitude_kp, aircraft.autopilot.roll_attitude_kd
        self.ixx = airframe.roll_inertia_kg_m2
        self.sb = airframe.wing_area_m2 * airframe.wing_span_m
        self.span = airframe.wing_span_m
        """Wing span b, m (the roll rate a reference may ask for scales with 2V/b)."""

    def aileron(self, aim: RollAim, state: FlightState) -> float:
        """Aileron command (-1..1) that closes `aim`."""
        p = state.pqr_frd[0]
        accel = aim.accel_rad_s2 + self.kd * (aim.rate_rad_s - p) + self.kp * aim.error_rad
        moment = self.ixx * accel - state.roll_moment_unaided_nm
        clda = self.clda_right if moment > 0.0 else self.clda_left
        aileron = moment / (max(state.qbar_pa, _QBAR_MIN_PA) * self.sb * clda)
        return max(-1.0, min(1.0, aileron))

    def accel_max(self, state: FlightState) -> float:
        """Roll acceleration a reference may ask for at this dynamic pressure, rad/s²."""
        return self.accel_share * max(state.qbar_pa, _QBAR_MIN_PA) * self.sb * self.clda / self.ixx

    def rate_max(self, state: FlightState) -> float:
        """Steady roll rate a reference may ask for at this airspeed, rad/s."""
        return self.rate_share * self.clda / -self.clp * 2.0 * state.airspeed_mps / self.span
