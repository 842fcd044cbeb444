"""Rotational channel (paper section V-D, eqs. 49–52, generalised): the cell's orientation.

The paper turns the cell by Q_ref = Q_HP * Q_LP (52): Q_HP integrates the high-passed Euler
rates (49–51), Q_LP is the tilt of the low-passed specific force (43–48). On aerobatic figures
that breaks: the Euler rates are singular at ±90° pitch (a loop passes there, and roll and
heading jump by 180°), the product of an absolute tilt with a separate rotation jumps whenever
the tilt does (a specific force along the seat axis changes sign at the knife edge of a roll or
in the pull of a split S), and a rotation integrated apart from the specific force can turn the
cell upside down while the aircraft presses its pilot into the seat. Here one orientation state
q does both jobs, a complementary filter on the rotation group (docs/washout.md derives it):

1. Onset: q ← q * exp(ω ΔT), ω = sigmoid(K_rot ω_A, L_ω) in body axes, the cell turning about
   its own axes as the aircraft about its own; its roll folded back at upside down
   (roll_fold.py), and only the share of it that keeps the cell's felt vertical within
   `max_false_tilt_deg` of the target's, or that turns it back (the rotation the specific force
   contradicts never accumulates).
2. Draw-back: q ← slerp(q, Q_LP) by the angle ω_HP · 2 tan(θ/2) · min(1, |f|/3 m/s²) ΔT, at
   most `tilt_rate_limit_rad_s` ΔT, with θ the angle to the target and |f| its force; a
   target more than a quarter turn away is approached the way that unwinds the cell's bank.

Linearised about the target, step 2 is θ̇ = ω + ω_HP (θ_LP − θ), i.e. θ = s/(s + ω_HP) θ_A +
ω_HP/(s + ω_HP) θ_LP: the paper's high-passed rotation plus low-passed tilt, the crossover at
ω_HP. Unlike the product, q cannot jump: per tick it moves by |ω| ΔT plus the draw-back step.
Nothing here is linear (quaternions, the fold, the bound, the draw-back law); the channel keeps
no filter state besides q and the fold's two angles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from app.constants import G0
from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.filters import sigmoid_limit
from app.washout.roll_fold import RollFold

_WOUND = 4.0 * math.pi / 3.0
"""|bank| (rad) beyond which a far target is approached the other way round: 60° past upside
down, so that a target just across the fold is still reached the short way."""
FULL_DRAW_MPS2 = 3.0
"""A target draws fully from this force on (m/s², 0.3 g; the gross-false-cue rule judges forces
from the same magnitude on, docs/fidelity.md); a weaker one, whose direction is hardly felt,
draws in proportion."""
_FELT = G0 / FULL_DRAW_MPS2
_NEAR_UPSIDE_DOWN = 3.1
"""Angle (rad) beyond which the draw-back law takes tan(θ/2) as at this angle (finite)."""


class RotationalChannel:
    """q_WH (H into W) from the aircraft's body rates (rad/s, in A) and the tilt target Q_LP."""

    def __init__(self, config: WashoutConfig, dt: float) -> None:
        self._k_rot = config.k_rot
        self._limit = config.rate_limit_rad_s
        self._omega_hp = config.omega_hp_rad_s
        self._max_step_rad = config.tilt_rate_limit_rad_s * dt
        self._max_false_tilt = math.radians(config.max_false_tilt_deg)
        self._dt = dt
        self.reset()

    def reset(self, q: Sequence[float] = quat.IDENTITY) -> None:
        """Start at orientation q (H into W), unfolded."""
        self.q: tuple[float, float, float, float] = (q[0], q[1], q[2], q[3])
        """The cell's orientation, H into W."""
        self.fold = RollFold(self.q)

    def step(
        self, omega_A: Sequence[float], q_lp: Sequence[float], strength: float
    ) -> tuple[float, float, float, float]:
        """The cell's orientation after one tick of body rates omega_A (rad/s) toward the tilt
        target q_lp of strength |f_tilt| / g0."""
        dt, k = self._dt, self._k_rot * self._dt
        w = sigmoid_limit((k * omega_A[0], k * omega_A[1], k * omega_A[2]), self._limit * dt)
        w = (self.fold.rate(w[0], dt), w[1], w[2])
        q = self._onset(w, quat.felt_vertical(q_lp))
        q = self._draw_back(q, q_lp, strength)
        self.fold.moved(self.q, q)
        self.q = q
        return q

    def _onset(self, w: tuple[float, float, float], felt: Sequence[float]):
        """q turned by the rate step w (rad, body axes), or by the share of it that leaves the
        felt vertical within the bound of the target's `felt` (or no further from it)."""
        before = _false_tilt(self.q, felt)
        q = quat.multiply(self.q, quat.exp(w))
        after = _false_tilt(q, felt)
        bound = max(self._max_false_tilt, before)
        if after <= bound:
            return q
        share = (bound - before) / (after - before)
        return quat.multiply(self.q, quat.exp((w[0] * share, w[1] * share, w[2] * share)))

    def _draw_back(self, q, q_lp: Sequence[float], strength: float):
        """q moved toward the target (module docstring, step 2)."""
        target = quat.same_hemisphere(q_lp, q)
        angle = quat.angle_between(q, target)
        if angle > 0.5 * math.pi and abs(self.fold.bank + _roll_toward(q, target)) > _WOUND:
            target = (-target[0], -target[1], -target[2], -target[3])  # the way that unwinds
            angle = 2.0 * math.pi - angle
        if angle < 1e-12:
            return q
        rate = self._omega_hp * 2.0 * math.tan(0.5 * min(angle, _NEAR_UPSIDE_DOWN))
        step = min(rate * self._dt, self._max_step_rad) * min(1.0, strength * _FELT)
        return quat.slerp_arc(q, target, min(1.0, step / angle))


def _false_tilt(q: Sequence[float], felt: Sequence[float]) -> float:
    """Angle (rad) between the vertical the cell q makes felt and `felt` (unit, in H)."""
    u = quat.felt_vertical(q)
    return math.acos(max(-1.0, min(1.0, u[0] * felt[0] + u[1] * felt[1] + u[2] * felt[2])))


def _roll_toward(q: Sequence[float], target: Sequence[float]) -> float:
    """Roll (rad, about the body x axis) of the rotation from q to target along the arc given."""
    c = quat.multiply(quat.conjugate(q), target)
    s = math.sqrt(c[1] * c[1] + c[2] * c[2] + c[3] * c[3])
    return 2.0 * math.atan2(s, c[0]) * c[1] / s if s > 1e-12 else 0.0
