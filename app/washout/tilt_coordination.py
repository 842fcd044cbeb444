"""Quaternion tilt coordination (paper section V-C, eqs. 42–48).

The cell is tilted so that the gravity felt in it points where the low-passed specific force of
the aircraft points. In our sign (f = a − g) the felt "up" in H must equal f̂ = f/|f|:
R_WH f̂ = e_z. With the paper's sign (f_paper = −f, g = −g0 e_z) eq. 44 reads

    n = (e_z × f̂)/|e_z × f̂|,  Θ = ∠(e_z, f̂)                            (44)

which rotates e_z onto f̂, i.e. W into H; q_WH is its conjugate: the rotation about
f̂ × e_z by Θ (eq. 43). Eq. 44 has no axis when f̂ = ±e_z: at +e_z the tilt is the identity,
at −e_z we take the half turn about x (a roll, as in the paper's Fig. 7). The heading is then
corrected about e_z so that the cell's x axis faces +x in the horizontal (eqs. 45–48; we take
σ = −atan2(R21, R11), the heading of the tilted x axis, where the paper prints atan2(R11, R12)).
The result depends on f̂ only, so it is continuous through both degenerate directions; it is
undefined only for f̂ = ±e_x (the cell's x axis vertical, where no heading exists).

The tilt target is the cell's sustained attitude (docs/washout.md, "Tilt coordination"): the
specific force of the aircraft, unfiltered (the rotational channel low-passes the way to it), held
where the force vanishes. A weak force far from home leans toward it: an aircraft hanging
inverted at −0.6 g is about to pull or roll out, and a cell that shows its force as 1 g upside
down would have to turn half over in the fraction of a second the force takes to change sign,
which the robot cannot. The target of a force of |f| = s g0 < g0 more than a quarter turn from
home is turned toward home by

    λ = min(arccos(s²), max_false_tilt_deg)                     (0 at 1 g, 60° below 0.71 g)

on the side of its own bank (kept within `SIDE_MARGIN` of upside down, where the side is a matter
of noise). The felt force keeps a component s² g0 ≤ |f| along the aircraft's, so the pilot is
never pushed the other way, and the cell is that much nearer to where a change of sign takes it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from app.constants import G0
from app.washout import quaternion as quat
from app.washout.config import WashoutConfig

_PARALLEL = 1e-9
"""|f̂ × e_z| below this: f̂ is taken as parallel or antiparallel to e_z."""


def tilt_quaternion(f: Sequence[float]) -> tuple[float, float, float, float]:
    """q_LP = q_corr * q_tilt (eqs. 43–48) that makes f (our sign, any length > 0) felt as up."""
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    fx, fy, fz = f[0] / norm, f[1] / norm, f[2] / norm
    # f̂ × e_z = (f_y, −f_x, 0)
    s = math.hypot(fx, fy)
    if s > _PARALLEL:
        q_tilt = quat.from_axis_angle((fy / s, -fx / s, 0.0), math.atan2(s, fz))  # (43, 44)
    elif fz > 0.0:
        q_tilt = quat.IDENTITY
    else:
        q_tilt = (0.0, 1.0, 0.0, 0.0)
    x_axis = quat.rotate(q_tilt, (1.0, 0.0, 0.0))  # first column of R(q_tilt) (45)
    sigma = -math.atan2(x_axis[1], x_axis[0])  # (47)
    q_corr = (math.cos(0.5 * sigma), 0.0, 0.0, math.sin(0.5 * sigma))  # (46)
    return quat.multiply(q_corr, q_tilt)  # (48)


def tilt_euler(f: Sequence[float]) -> tuple[float, float, float, float]:
    """Eq. 42 in our sign: roll α = atan2(f_y, f_z), pitch β = atan2(−f_x, f_z / cos α), yaw 0."""
    alpha = math.atan2(f[1], f[2])
    c = math.cos(alpha)
    r = f[2] / c if abs(c) > 1e-6 else f[1] / math.sin(alpha)
    beta = math.atan2(-f[0], r)
    return quat.from_euler_zyx(alpha, beta, 0.0)


SIDE_MARGIN = math.radians(30.0)
"""Within this of upside down the side a leaning target leans to is kept, rad."""
_QUARTER = math.cos(math.pi / 4)
"""|w| of a rotation by a quarter turn: targets nearer home than that do not lean."""


class TiltCoordination:
    """The tilt target Q_LP from the (compensated) specific force: held where that force
    vanishes, leaned toward home where it is weak and far from home (module docstring)."""

    def __init__(self, config: WashoutConfig) -> None:
        self._method = tilt_quaternion if config.tilt_method == "quaternion" else tilt_euler
        self._hold_below = config.tilt_hold_below_mps2
        self._max_lean = math.radians(config.max_false_tilt_deg)
        self.reset()

    def reset(self) -> None:
        self._q: tuple[float, float, float, float] = quat.IDENTITY
        self._side = 1.0

    def step(self, f_tilt: Sequence[float]) -> tuple[tuple[float, float, float, float], float]:
        """(Q_LP, s): the target (H into W) for the tilt input f_tilt (m/s², in A, our sign) and
        its strength s = |f_tilt| / g0."""
        norm = math.sqrt(f_tilt[0] ** 2 + f_tilt[1] ** 2 + f_tilt[2] ** 2)
        if norm >= self._hold_below:
            self._q = quat.same_hemisphere(self._method(f_tilt), self._q)
        q, strength = self._q, norm / G0
        b = quat.bank(q)
        if abs(b) < math.pi - SIDE_MARGIN:
            self._side = 1.0 if b >= 0.0 else -1.0
        if strength >= 1.0 or abs(q[0]) > _QUARTER:
            return q, strength
        lean = min(self._max_lean, math.acos(strength * strength))
        for home in (quat.IDENTITY, (-1.0, 0.0, 0.0, 0.0)):  # the two ways home
            arc = quat.arc_angle(q, home)
            leaned = quat.slerp_arc(q, home, min(1.0, lean / arc))
            if quat.bank(leaned) * self._side >= 0.0:
                break
        return leaned, strength
