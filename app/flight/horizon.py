"""The horizon kinds: level, bank, inverted, load_factor, pitch (gains in aircraft/<model>.toml).

- Bank (from the attitude matrix, app/flight/geometry.py `horizon_bank`, unwrapped over the
  run so that a target past ±180° is a target like any other): the reference φ_r slews to the
  segment's target at the roll rate, p = φ̇_r + k_φ (φ_r − φ). With the nose within 10° of the
  vertical the bank is undefined: the roll is held still (p = 0) and φ_r follows φ.
- Altitude hold (kinds level, bank, inverted; works upright and inverted): a vertical
  acceleration command a_c = k_h (h_ref − h) − k_ḣ ḣ, bounded, becomes the load factor that
  supplies it at bank φ, n = (1 + a_c/g) cos φ / max(cos² φ, ¼) (app/flight/figures.py
  `blended_load_factor`).
- Pitch hold (kind pitch): q_c = k_θ (θ_r − θ) with θ the nose's elevation,
  n = cos θ cos φ + q_c V/g.
- Load factor (kind load_factor): the segment's n with the bank held; once the nose is more
  than 60° from the horizon (where the bank loses its meaning) the wings are held in the plane
  they are in (`figures.PlaneHold`) for the rest of the segment, so a pull through the vertical
  does not roll.
"""

from __future__ import annotations

import math

from app.constants import G0
from app.flight.config import AircraftFile, Segment
from app.flight.figures import PlaneHold, blended_load_factor, clip
from app.flight.geometry import (
    cross,
    horizon_bank,
    lift_axis,
    nose_elevation,
    perpendicular,
    unit,
)
from app.flight.model import FlightState
from app.flight.roll import RollAim

BANK_REACHED_RAD = math.radians(2.0)
"""|bank - target| under which `until = 'bank_reached'` holds."""
NEAR_VERTICAL_RAD = math.radians(80.0)
"""Nose elevation beyond which the horizon kinds hold the roll still (no bank to hold)."""
PLANE_HOLD_RAD = math.radians(60.0)
"""Nose elevation beyond which a load_factor pull holds the wings in its plane, not the bank."""
ALTITUDE_HOLD = ("level", "bank", "inverted")


def wrap(angle: float) -> float:
    """Angle in [-π, π), rad."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class BankTracker:
    """The wings' bank against the horizon, unwrapped over the whole run (rad)."""

    def __init__(self) -> None:
        self.bank = 0.0
        self._last: float | None = None

    def update(self, state: FlightState) -> float:
        phi = horizon_bank(state.axes_ned)
        if self._last is None:
            self.bank = phi
        else:
            self.bank += wrap(phi - self._last)
        self._last = phi
        return self.bank


class HorizonHold:
    """One horizon-kind segment (module docstring)."""

    def __init__(self, segment: Segment, aircraft: AircraftFile, bank: BankTracker,
                 state: FlightState, dt_s: float):  # fmt: skip
        self.segment, self.aircraft, self.gains = segment, aircraft, aircraft.autopilot
        self.tracker, self.dt_s = bank, dt_s
        self.roll_rate_max = math.radians(aircraft.roll_rate_max_deg_s)
        phi = wrap(bank.bank)
        if segment.kind == "inverted":
            side = -1.0 if segment.bank_deg < 0.0 else 1.0
            delta = wrap(side * math.pi - phi)
            if abs(abs(delta) - math.pi) < math.radians(10.0):
                delta = side * abs(delta)  # from near wings level: roll the way asked
        elif segment.kind in ("bank", "load_factor"):
            delta = wrap(math.radians(segment.bank_deg) - phi)
        else:
            delta = wrap(-phi)
        self.bank_ref = bank.bank
        self.bank_target = bank.bank + delta
        self.altitude_ref_m = state.altitude_m
        self.plane: PlaneHold | None = None

    @property
    def bank_reached(self) -> bool:
        return (
            self.bank_ref == self.bank_target
            and abs(self.tracker.bank - self.bank_target) < BANK_REACHED_RAD
        )

    def command(self, state: FlightState) -> tuple[float, float | RollAim]:
        """Load-factor target (g) and roll-rate command (rad/s), or the roll aim of the plane
        hold."""
        if self.segment.kind == "load_factor" and (
            self.plane is not None or abs(nose_elevation(state.axes_ned)) > PLANE_HOLD_RAD
        ):
            return self._pull_in_plane(state)
        return self._load_factor_target(state), self._roll_rate(state)

    def _roll_rate(self, state: FlightState) -> float:
        g = self.gains
        if abs(nose_elevation(state.axes_ned)) > NEAR_VERTICAL_RAD:
            self.bank_ref = self.tracker.bank
            return 0.0
        rate = math.radians(self.segment.roll_rate_deg_s) * self.dt_s
        step = clip(self.bank_target - self.bank_ref, -rate, rate)
        self.bank_ref += step
        return clip(
            step / self.dt_s + g.bank_kp * (self.bank_ref - self.tracker.bank),
            -self.roll_rate_max,
            self.roll_rate_max,
        )

    def _load_factor_target(self, state: FlightState) -> float:
        seg, g = self.segment, self.gains
        phi = horizon_bank(state.axes_ned)
        if seg.kind in ALTITUDE_HOLD:
            a_c = clip(
                g.altitude_kp * (self.altitude_ref_m - state.altitude_m)
                - g.altitude_kd * state.climb_rate_mps,
                -g.vertical_accel_max_mps2,
                g.vertical_accel_max_mps2,
            )
            return blended_load_factor(1.0 + a_c / G0, math.cos(phi))
        if seg.kind == "pitch":
            theta = nose_elevation(state.axes_ned)
            q_c = g.pitch_kp * (math.radians(seg.pitch_deg) - theta)
            return math.cos(theta) * math.cos(phi) + q_c * state.airspeed_mps / G0
        return seg.load_factor

    def _pull_in_plane(self, state: FlightState) -> tuple[float, float]:
        if self.plane is None:
            v = unit(state.v_ned_mps)
            normal = unit(cross(v, unit(perpendicular(lift_axis(state.axes_ned), v))))
            self.plane = PlaneHold(state.position_ned_m, normal, self.gains)
        n = self.segment.load_factor
        return n, self.plane.roll_aim(state, self.plane.in_plane_lift(state), n)
