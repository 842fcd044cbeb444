"""The maneuver autopilot: scenario segments → elevator, aileron, rudder, throttle.

Three loops, each a few lines (gains in aircraft/<model>.toml, all angles in rad):

- Pitch: a load-factor command n_c (from the segment, the altitude hold or the pitch hold),
  onset-rate limited and clipped to the aircraft's limits, tracked by a PI on the measured n_z
  with pitch-rate damping:  δ_e = -(k_p e_n + k_i ∫e_n) + k_q q,  e_n = n_c - n_z.
- Altitude hold (works upright and inverted): a vertical acceleration command
  a_c = k_h (h_ref - h) - k_ḣ ḣ, bounded, becomes the load factor that supplies it at bank φ,
  n_c = (1 + a_c/g) cos φ / max(cos² φ, 1/4)  (exact for |φ| ≤ 60° and near 180°; through the
  knife-edge part of a roll it blends smoothly through 0 g).
- Roll: the bank reference φ_r slews to the segment's target at the roll rate; bank → roll rate
  → aileron:  p_c = φ̇_r + k_φ (φ_r - φ),  δ_a = k_p (p_c - p) + k_i ∫(p_c - p).  The bank is
  unwrapped so that a 360° roll is a target like any other.
- Yaw: δ_r = -k_β β (sideslip to rudder; JSBSim rudder > 0 yaws left).
- Throttle: trim + k_V (V_trim - V), in [0, 1].

Segments run in order, each for its `duration_s` or until its condition holds; after the last,
its target stays held.
"""

from __future__ import annotations

import math

from app.constants import G0
from app.flight.config import AircraftFile, Segment
from app.flight.model import Controls, FlightState

BANK_REACHED_RAD = math.radians(2.0)
"""|bank - target| under which `until = 'bank_reached'` holds."""
_MIN_COS2 = 0.25
_ALTITUDE_HOLD = ("level", "bank", "inverted", "roll")


def wrap(angle: float) -> float:
    """Angle in [-π, π), rad."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class ManeuverAutopilot:
    """Flies `segments` with the gains and limits of `aircraft`.

    Args:
        segments: the scenario's maneuver segments, flown in order.
        aircraft: the aircraft file (limits, gains).
        trim_throttle: throttle of the trimmed aircraft, 0..1.
        trim_airspeed_mps: true airspeed held by the throttle, m/s.
        dt_s: time step, s.
    """

    def __init__(
        self,
        segments: list[Segment],
        aircraft: AircraftFile,
        trim_throttle: float,
        trim_airspeed_mps: float,
        dt_s: float,
    ) -> None:
        if not segments:
            raise ValueError("the maneuver autopilot needs at least one segment")
        self.segments = segments
        self.aircraft = aircraft
        self.gains = aircraft.autopilot
        self.trim_throttle = trim_throttle
        self.trim_airspeed_mps = trim_airspeed_mps
        self.dt_s = dt_s
        self.roll_rate_max = math.radians(aircraft.roll_rate_max_deg_s)
        self.index = -1
        self.segment_t_s = 0.0
        self.bank = 0.0
        """Unwrapped measured bank, rad."""
        self.bank_prev = 0.0
        self.bank_ref = 0.0
        self.bank_target = 0.0
        self.altitude_ref_m = 0.0
        self.n_command = 1.0
        self.n_integral = 0.0
        self.p_integral = 0.0
        self.started = False

    @property
    def segment(self) -> Segment:
        return self.segments[max(self.index, 0)]

    @property
    def phase(self) -> str:
        """Name of the segment being flown."""
        return self.segment.name

    def update(self, state: FlightState) -> Controls:
        """Controls for the next step, from the state just measured."""
        phi = state.euler_rad[0]
        if not self.started:
            self.bank = self.bank_prev = phi
            self.n_command = state.load_factor
            self.started = True
        self.bank += wrap(phi - self.bank_prev)
        self.bank_prev = phi
        if self.index < 0 or self._segment_done(state):
            self._start_next(state)
        self.segment_t_s += self.dt_s
        return Controls(
            elevator=self._elevator(state),
            aileron=self._aileron(state),
            rudder=-self.gains.sideslip_k * state.sideslip_rad,
            throttle=_clip(
                self.trim_throttle
                + self.gains.airspeed_kp * (self.trim_airspeed_mps - state.airspeed_mps),
                0.0,
                1.0,
            ),
        )

    def _segment_done(self, state: FlightState) -> bool:
        seg = self.segment
        if self.index == len(self.segments) - 1:
            return False  # the last target stays held
        if self.segment_t_s >= seg.duration_s - 1e-9:
            return True
        pitch = math.degrees(state.euler_rad[1])
        if seg.until == "bank_reached":
            return (
                self.bank_ref == self.bank_target
                and abs(self.bank - self.bank_target) < BANK_REACHED_RAD
            )
        if seg.until == "pitch_above":
            return pitch > seg.pitch_deg
        if seg.until == "pitch_below":
            return pitch < seg.pitch_deg
        return False

    def _start_next(self, state: FlightState) -> None:
        self.index += 1
        self.segment_t_s = 0.0
        seg = self.segment
        phi = wrap(self.bank)
        if seg.kind == "roll":
            delta = math.radians(seg.roll_deg)
        elif seg.kind == "inverted":
            side = -1.0 if seg.bank_deg < 0.0 else 1.0
            delta = wrap(side * math.pi - phi)
            if abs(abs(delta) - math.pi) < math.radians(10.0):
                delta = side * abs(delta)  # from near wings level: roll the way asked
        elif seg.kind in ("bank", "load_factor"):
            delta = wrap(math.radians(seg.bank_deg) - phi)
        else:
            delta = wrap(-phi)
        self.bank_ref = self.bank
        self.bank_target = self.bank + delta
        self.altitude_ref_m = state.altitude_m

    def _aileron(self, state: FlightState) -> float:
        g = self.gains
        rate = math.radians(self.segment.roll_rate_deg_s) * self.dt_s
        step = _clip(self.bank_target - self.bank_ref, -rate, rate)
        self.bank_ref += step
        p_command = _clip(
            step / self.dt_s + g.bank_kp * (self.bank_ref - self.bank),
            -self.roll_rate_max,
            self.roll_rate_max,
        )
        error = p_command - state.pqr_frd[0]
        if g.roll_rate_ki > 0.0:
            self.p_integral = _clip(
                self.p_integral + error * self.dt_s, -1.0 / g.roll_rate_ki, 1.0 / g.roll_rate_ki
            )
        return _clip(g.roll_rate_kp * error + g.roll_rate_ki * self.p_integral, -1.0, 1.0)

    def _load_factor_target(self, state: FlightState) -> float:
        seg, g = self.segment, self.gains
        phi, theta = state.euler_rad[0], state.euler_rad[1]
        if seg.kind in _ALTITUDE_HOLD:
            a_c = _clip(
                g.altitude_kp * (self.altitude_ref_m - state.altitude_m)
                - g.altitude_kd * state.climb_rate_mps,
                -g.vertical_accel_max_mps2,
                g.vertical_accel_max_mps2,
            )
            c = math.cos(phi)
            return (1.0 + a_c / G0) * c / max(c * c, _MIN_COS2)
        if seg.kind == "pitch":
            q_c = g.pitch_kp * (math.radians(seg.pitch_deg) - theta)
            return math.cos(theta) * math.cos(phi) + q_c * state.airspeed_mps / G0
        return seg.load_factor

    def _elevator(self, state: FlightState) -> float:
        g, a = self.gains, self.aircraft
        target = _clip(self._load_factor_target(state), a.load_factor_min, a.load_factor_max)
        onset = g.load_factor_rate_g_s * self.dt_s
        self.n_command += _clip(target - self.n_command, -onset, onset)
        error = self.n_command - state.load_factor
        if g.load_factor_ki > 0.0:
            self.n_integral = _clip(
                self.n_integral + error * self.dt_s, -1.0 / g.load_factor_ki, 1.0 / g.load_factor_ki
            )
        elevator = -(g.load_factor_kp * error + g.load_factor_ki * self.n_integral)
        return _clip(elevator + g.pitch_rate_kd * state.pqr_frd[1], -1.0, 1.0)
