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
"""

from __future__ import annotations

import math
from collections.abc import Sequence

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


class TiltCoordination:
    """Q_LP from the (compensated) low-passed specific force, held where that force vanishes and
    optionally rate limited."""

    def __init__(self, config: WashoutConfig, dt: float) -> None:
        self._method = tilt_quaternion if config.tilt_method == "quaternion" else tilt_euler
        self._hold_below = config.tilt_hold_below_mps2
        self._max_step_rad = config.tilt_rate_limit_rad_s * dt
        self._q: tuple[float, float, float, float] = quat.IDENTITY

    def reset(self) -> None:
        self._q = quat.IDENTITY

    def step(self, f_lp: Sequence[float]) -> tuple[float, float, float, float]:
        """Q_LP (H into W) for the low-passed specific force f_lp (m/s², in A, our sign)."""
        if math.sqrt(f_lp[0] ** 2 + f_lp[1] ** 2 + f_lp[2] ** 2) >= self._hold_below:
            target = quat.same_hemisphere(self._method(f_lp), self._q)
            if self._max_step_rad > 0.0:
                angle = quat.angle_between(self._q, target)
                if angle > self._max_step_rad:
                    target = quat.slerp(self._q, target, self._max_step_rad / angle)
            self._q = target
        return self._q
