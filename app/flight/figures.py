"""The figure kinds: pull, line, roll, barrel roll, flown by the geometry of the flight path.

Each element turns the flight state into a load-factor target n (g, for the elevator loop of
app/flight/autopilot.py) and a roll aim (app/flight/roll.py: the roll angle still to go about
the nose, and the rate and acceleration of the reference). Everything is a vector in local NED;
the only angles are between vectors about an axis (app/flight/geometry.py), so a figure flies
through the vertical like any other attitude.

A figure element starts from a `Track`: the line u it flies along (unit), a point on it and the
lift direction ℓ_0 ⊥ u its roll angles count from. An element hands the next one the track it
ends on (the exact exit line of a pull, the lift reached by a roll), so the lines of a figure are
its geometry, not where the aircraft happened to be.

- Line hold (kinds `line`, `roll`): the lift carries the weight's part across the line,
  |up_⊥u| g along w_u = unit(up_⊥u), and corrects the offset e_p and velocity e_v
  perpendicular to u with a = −k_p e_p − k_d e_v (|a| ≤ a_max):
      n = |up_⊥u| c / max(c², ¼) + (a·ℓ̂)/g,   c = ℓ̂·w_u,
  the weight blended as the altitude hold of the horizon kinds does (exact within 60° of w_u,
  through 0 g at a knife edge), the correction projected on the wings' lift axis ℓ̂. Where the
  line is held still, top rudder carries the weight's part across the wings. The roll reference
  ρ_r slews through the roll angle at up to the roll rate, accelerating and braking so that it
  stops on each point (pausing `hold_s` between `points`), never asking more than the aileron
  gives at this speed; the lift aims at ℓ_r = ℓ_0 turned by ρ_r about u.
- Pull: in the plane (u, ℓ_0), normal m = u × ℓ_0, the flight path angle θ_p = atan2(v·ℓ_0, v·u)
  (unwrapped) runs from 0 to the pull's angle Θ. The turn rate of the flight path is
  ω = g (n − up·d)/V with d = unit(m × v) the in-plane lift direction, so
      n = min(n_pull, up·d + V k_Θ (Θ − θ_p)/g)
  pulls at n_pull and closes on the exit line without overshoot. The lift aims at d tilted out of
  the plane by the acceleration −k_p e_m − k_d v_m + g up·m that holds the plane (offset e_m,
  velocity v_m along m); the angle of attack limit of the elevator loop eases the pull over the
  top of a slow loop.
- Barrel roll: around the entry line u the velocity perpendicular to it runs round a circle
  through zero, v_r = (A/ω)(sin ϑ ℓ_0 + (1 − cos ϑ) s_0), s_0 = ±u × ℓ_0, A = (n_0 − 1) g, as
  the angle ϑ turns once round at the roll rate ω (starting and stopping at the rate the g may
  build, so the pull eases in and out); its acceleration a_r = (A/ω) ϑ̇ (cos ϑ ℓ_0 + sin ϑ s_0)
  turns with the roll. v_r returns to zero after each turn, so the nose circles the entry
  direction and comes back to it. The lift supplies
      ℓ = a_r + k_v (v_r − v_⊥u) + g·up,  taken perpendicular to the velocity:
  n = |ℓ_⊥v|/g ≥ n_0 − 2 > 0, and the lift aims at ℓ_⊥v (the roll rate fed forward is the rate
  at which that direction turns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.constants import G0
from app.flight.config import AutopilotGains, Segment
from app.flight.geometry import (
    UP,
    Vec,
    angle_about,
    combine,
    cross,
    dot,
    lift_axis,
    line_of_flight,
    norm,
    perpendicular,
    rotated,
    scaled,
    snapped_lift,
    unit,
)
from app.flight.model import FlightState
from app.flight.roll import RollAim, RollModel

ROLL_REACHED_RAD = math.radians(2.0)
"""A roll is complete when its reference has arrived and the lift is within this of it."""
PULL_REACHED_RAD = math.radians(1.0)
"""A pull is complete when the flight path is within this of the exit line."""
PLANE_TILT_MAX = 0.35
"""Largest out-of-plane tilt of the pull's lift direction, rad (≈ 20°)."""
_MIN_COS2 = 0.25


def clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def blended_load_factor(magnitude_g: float, c: float) -> float:
    """Load factor that supplies `magnitude_g` g along a direction at cos `c` from the lift axis:
    exact for |c| ≥ ½, through 0 g at c = 0 (a knife edge)."""
    return magnitude_g * c / max(c * c, _MIN_COS2)


@dataclass(frozen=True)
class Track:
    """Where a figure element starts: the line it flies along and its roll reference (NED)."""

    point: Vec
    """A point of the line, m (position relative to the start of the run)."""
    direction: Vec
    """Unit direction u of the line."""
    lift: Vec
    """Unit lift direction ℓ_0 ⊥ u that roll angles count from."""

    @staticmethod
    def of(state: FlightState) -> Track:
        """The track of a figure started from the state: the line of flight (made level near
        the horizon) and the lift axis (turned onto a quarter position when near one)."""
        u = line_of_flight(state.v_ned_mps)
        return Track(state.position_ned_m, u, snapped_lift(u, lift_axis(state.axes_ned)))

    @staticmethod
    def climbing(state: FlightState, climb_rad: float) -> Track:
        """A new line from the state's position along its heading at flight-path angle
        `climb_rad` (the heading of the nose when the flight path is vertical)."""
        heading = perpendicular(state.v_ned_mps, UP)
        if norm(heading) < 1e-3 * norm(state.v_ned_mps):
            heading = perpendicular(state.axes_ned[0], UP)
        u = combine(math.cos(climb_rad), unit(heading), math.sin(climb_rad), UP)
        return Track(state.position_ned_m, u, snapped_lift(u, lift_axis(state.axes_ned)))


class LineHold:
    """The lift acceleration that keeps the flight path on a line (module docstring)."""

    def __init__(self, track: Track, gains: AutopilotGains):
        self.point, self.u = track.point, track.direction
        self.gains = gains
        up = perpendicular(UP, self.u)
        self.weight = norm(up)
        """Part of the weight the lift carries on this line, g (1 level, 0 vertical)."""
        self.up = scaled(1.0 / self.weight, up) if self.weight > 1e-9 else up

    def load_factor(self, state: FlightState) -> float:
        g = self.gains
        offset = perpendicular(combine(1.0, state.position_ned_m, -1.0, self.point), self.u)
        drift = perpendicular(state.v_ned_mps, self.u)
        a = combine(-g.altitude_kp, offset, -g.altitude_kd, drift)
        size = norm(a)
        if size > g.vertical_accel_max_mps2:
            a = scaled(g.vertical_accel_max_mps2 / size, a)
        axis = lift_axis(state.axes_ned)
        correction = dot(a, axis) / G0
        if self.weight < 1e-9:
            return correction
        return blended_load_factor(self.weight, dot(self.up, axis)) + correction


def aim_at(state: FlightState, target: Vec, rate: float = 0.0, accel: float = 0.0) -> RollAim:
    """The roll aim that turns the lift axis onto `target` (NED) about the nose."""
    axes = state.axes_ned
    return RollAim(angle_about(axes[0], lift_axis(axes), target), rate, accel)


class Slew:
    """A reference angle (rad) that moves to each target at up to a rate (rad/s), accelerating
    and braking at an acceleration (rad/s²) so that it stops there; `rate_now`, `accel_now` are
    its current rate and acceleration."""

    def __init__(self, dt_s: float):
        self.dt_s = dt_s
        self.angle = self.rate_now = self.accel_now = 0.0

    def toward(self, target: float, rate: float, accel: float) -> bool:
        """One step towards `target` at up to `rate` and `accel`; True once there (at rest)."""
        remaining = target - self.angle
        wanted = math.copysign(min(rate, math.sqrt(2.0 * accel * abs(remaining))), remaining)
        dv = clip(wanted - self.rate_now, -accel * self.dt_s, accel * self.dt_s)
        self.rate_now += dv
        self.accel_now = dv / self.dt_s
        step = self.rate_now * self.dt_s
        if abs(step) >= abs(remaining) or step * remaining < 0.0:
            self.angle, self.rate_now, self.accel_now = target, 0.0, 0.0
            return True
        self.angle += step
        return False


class RollOnLine:
    """Kinds `line` (roll_deg 0) and `roll`: a roll about the flight path, holding the line."""

    def __init__(self, segment: Segment, track: Track, gains: AutopilotGains, roll: RollModel,
                 dt_s: float):  # fmt: skip
        self.track, self.model, self.dt_s = track, roll, dt_s
        self.hold = LineHold(track, gains)
        total = math.radians(segment.roll_deg) if segment.kind == "roll" else 0.0
        self.points = [total * (k + 1) / segment.points for k in range(segment.points)]
        self.total = total
        self.rate = math.radians(segment.roll_rate_deg_s)
        self.roll = Slew(dt_s)
        self.hold_s = segment.hold_s
        self.paused_s = 0.0
        self.error = 0.0

    def command(self, state: FlightState) -> tuple[float, RollAim]:
        if self.points and self.paused_s <= 0.0:
            rate = min(self.rate, self.model.rate_max(state))
            if self.roll.toward(self.points[0], rate, self.model.accel_max(state)):
                self.points.pop(0)
                self.paused_s = self.hold_s if self.points else 0.0
        else:
            self.paused_s -= self.dt_s
        r = self.roll
        aim = aim_at(state, rotated(self.track.lift, self.track.direction, r.angle), r.rate_now,
                     r.accel_now)  # fmt: skip
        self.error = aim.error_rad
        return self.hold.load_factor(state), aim

    def weight_across(self, state: FlightState) -> float:
        """The weight's part across the wings (along the left wing, g) that the lift cannot
        carry, while the roll is still: what top rudder holds up (none while rolling fast)."""
        still = max(0.0, 1.0 - abs(self.roll.rate_now) / self.rate)
        return -still * self.hold.weight * dot(state.axes_ned[1], self.hold.up)

    @property
    def complete(self) -> bool:
        return not self.points and abs(self.error) < ROLL_REACHED_RAD

    def exit_track(self, state: FlightState) -> Track:
        t = self.track
        return Track(t.point, t.direction, rotated(t.lift, t.direction, self.total))


class PlaneHold:
    """Keeps the wings' lift in a plane through the flight path (normal `normal`, NED) while the
    elevator pulls or pushes: aims the lift at the in-plane perpendicular of the velocity,
    tilted by the acceleration that holds the plane (module docstring)."""

    def __init__(self, point: Vec, normal: Vec, gains: AutopilotGains):
        self.point, self.normal, self.gains = point, normal, gains

    def in_plane_lift(self, state: FlightState) -> Vec:
        """d = unit(m × v): the lift direction in the plane, perpendicular to the velocity."""
        return unit(cross(self.normal, state.v_ned_mps))

    def roll_aim(self, state: FlightState, d: Vec, n: float) -> RollAim:
        """The roll aim that holds the lift axis on d, tilted out of the plane so that the load
        factor n (pull or push) also supplies the acceleration back into it."""
        g, m = self.gains, self.normal
        offset = dot(state.position_ned_m, m) - dot(self.point, m)
        across = -g.altitude_kp * offset - g.altitude_kd * dot(state.v_ned_mps, m)
        across += G0 * dot(UP, m)
        tilt = clip(across / (n * G0), -PLANE_TILT_MAX, PLANE_TILT_MAX) if abs(n) > 0.5 else 0.0
        return aim_at(state, unit(combine(1.0, d, tilt, m)))


class Pull:
    """Kind `pull`: turn the flight path through `angle_deg` in the plane of the lift."""

    def __init__(self, segment: Segment, track: Track, gains: AutopilotGains, state: FlightState):
        self.u, self.lift0 = track.direction, track.lift
        self.plane = PlaneHold(state.position_ned_m, cross(self.u, self.lift0), gains)
        self.angle = math.radians(segment.angle_deg)
        self.n_pull = segment.load_factor
        self.gains = gains
        self.turned = 0.0
        """Flight path angle θ_p turned through so far, rad (unwrapped)."""
        self._raw = 0.0

    def command(self, state: FlightState) -> tuple[float, RollAim]:
        v = state.v_ned_mps
        raw = math.atan2(dot(v, self.lift0), dot(v, self.u))
        self.turned += (raw - self._raw + math.pi) % (2.0 * math.pi) - math.pi
        self._raw = raw
        d = self.plane.in_plane_lift(state)
        closing = dot(UP, d) + norm(v) * self.gains.pull_angle_kp * (self.angle - self.turned) / G0
        n = min(self.n_pull, closing)
        return n, self.plane.roll_aim(state, d, n)

    @property
    def complete(self) -> bool:
        return self.angle - self.turned < PULL_REACHED_RAD

    def exit_track(self, state: FlightState) -> Track:
        c, s = math.cos(self.angle), math.sin(self.angle)
        return Track(state.position_ned_m, combine(c, self.u, s, self.lift0),
                     combine(c, self.lift0, -s, self.u))  # fmt: skip


class BarrelRoll:
    """Kind `barrel_roll`: the lift turns around the entry line while pulling (module docstring)."""

    def __init__(self, segment: Segment, track: Track, gains: AutopilotGains, state: FlightState,
                 dt_s: float):  # fmt: skip
        self.track, self.gains, self.dt_s = track, gains, dt_s
        u = track.direction
        self.side = scaled(math.copysign(1.0, segment.roll_deg), cross(u, track.lift))
        self.omega = math.radians(segment.roll_rate_deg_s)
        self.radius_mps = (segment.load_factor - 1.0) * G0 / self.omega
        """Radius A/ω of the circle the perpendicular velocity runs round, m/s."""
        self.onset = gains.load_factor_rate_g_s * G0 / self.radius_mps
        """Angular acceleration of ϑ at which the g builds at its onset rate, rad/s²."""
        self.turn = Slew(dt_s)
        self.total = abs(math.radians(segment.roll_deg))
        self.v0 = perpendicular(state.v_ned_mps, u)
        self.done = False
        self.aim: Vec | None = None

    def command(self, state: FlightState) -> tuple[float, RollAim]:
        t, turn = self.track, self.turn
        self.done = self.done or turn.toward(self.total, self.omega, self.onset)
        c, s = math.cos(turn.angle), math.sin(turn.angle)
        r = self.radius_mps
        accel = scaled(r * turn.rate_now, combine(c, t.lift, s, self.side))
        v_ref = combine(1.0, self.v0, r, combine(s, t.lift, 1.0 - c, self.side))
        v = state.v_ned_mps
        drift = combine(1.0, v_ref, -1.0, perpendicular(v, t.direction))
        wanted = combine(1.0, accel, self.gains.barrel_velocity_kp, drift)
        along = unit(v)
        lift = perpendicular(combine(1.0, wanted, G0, UP), along)
        size = norm(lift)
        aim = scaled(1.0 / size, lift)
        rate = 0.0 if self.aim is None else angle_about(along, self.aim, aim) / self.dt_s
        self.aim = aim
        return size / G0, aim_at(state, aim, rate)

    @property
    def complete(self) -> bool:
        return self.done

    def exit_track(self, state: FlightState) -> Track:
        return Track(state.position_ned_m, self.track.direction, self.track.lift)
