"""The washout step (paper section V, Fig. 5): aircraft cue → head reference of the cell.

One tick, no I/O:

1. Sign (docs/conventions.md): the paper's specific force is −f; we keep f = a − g and gravity
   g_A = R_LA^T (0, 0, −g0) in A, so the aircraft's acceleration is a_A = f_A + g_A (eq. 37).
2. Tilt input: f_A and g_A are low-passed (first order, ω_HP); a_LP = f_LP + g_LP is
   compensated for negative G (eqs. 53–54) and f_tilt = a_LP − g_LP (eq. 39) gives Q_LP (43–48).
3. Rotation: Q_HP from the high-passed Euler rates (49–51); Q_ref = Q_HP * Q_LP (52), kept in
   the hemisphere of the previous tick so that it never flips sign.
4. Translation: a_A shown in the cell's axes, limited and high-passed (section V-A) → p, v.
5. Outputs: ω_WH from the change of Q_ref over the tick, f_H = R_WH^T (a_W − g_W).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.constants import G0
from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.filters import LinearFilter, low_pass_first_order
from app.washout.negative_g import compensate_negative_g
from app.washout.rotational import RotationalChannel
from app.washout.tilt_coordination import TiltCoordination
from app.washout.translational import TranslationalChannel

_GRAVITY_L = (0.0, 0.0, -G0)
"""Gravity in L and in W (both z up), m/s²."""


def _floats(v: Sequence[float]) -> list[float]:
    """Python floats: the per-tick arithmetic is scalar and numpy scalars are slow at it."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


@dataclass
class WashoutOutput:
    p_WH: np.ndarray
    """(3,) head reference position, m, in W."""
    q_WH: np.ndarray
    """(4,) head reference orientation [w, x, y, z], H into W; continuous (no sign flips)."""
    v_WH: np.ndarray
    """(3,) its velocity, m/s, in W."""
    omega_WH: np.ndarray
    """(3,) its angular velocity in W axes, rad/s (over the last tick)."""
    f_H: np.ndarray
    """(3,) specific force the cell is meant to produce at the head, in H, m/s² (f = a − g)."""


class Washout:
    """Modified washout filter of the paper's Fig. 5, one `step` per base period ΔT."""

    def __init__(self, config: WashoutConfig, dt: float, neutral_p_WH: np.ndarray) -> None:
        if not (math.isfinite(dt) and 0.0 < dt <= 0.1):
            raise ValueError(f"washout sample time dt = {dt!r} s, expected 0 < dt <= 0.1 s")
        neutral = np.asarray(neutral_p_WH, float)
        if neutral.shape != (3,) or not np.all(np.isfinite(neutral)):
            raise ValueError(f"neutral_p_WH = {neutral_p_WH!r}, expected 3 finite numbers (m)")
        self.config = config
        self.dt = dt
        self.neutral_p_WH = neutral
        num, den = low_pass_first_order(config.omega_hp_rad_s)
        self._low_pass = LinearFilter(num, den, dt, channels=6)  # f_A and g_A
        self._tilt = TiltCoordination(config, dt)
        self._rotational = RotationalChannel(config, dt)
        self.translational = TranslationalChannel(config, dt)
        self.reset()

    def reset(self) -> None:
        """Back to rest: the cell at neutral and upright, the filters in steady level flight."""
        self._low_pass.reset((0.0, 0.0, G0) + _GRAVITY_L)
        self._tilt.reset()
        self._rotational.reset()
        self.translational.reset()
        self._q: tuple[float, float, float, float] = quat.IDENTITY

    def step(
        self,
        f_A: Sequence[float],
        omega_A: Sequence[float],
        q_LA: Sequence[float],
        euler_rad: Sequence[float],
        euler_rate_rad_s: Sequence[float],
    ) -> WashoutOutput:
        """Head reference for one cue (units and frames of docs/conventions.md).

        f_A: specific force in A, m/s² (level flight (0, 0, +9.81)); omega_A: body rates in A,
        rad/s (unused: the paper's rotational channel takes the Euler rates); q_LA: attitude
        [w, x, y, z], A into L; euler_rad: the aircraft's Euler angles (roll φ right wing down,
        pitch θ nose up, heading ψ clockwise from north: the FRD/NED convention of the cue, see
        docs/conventions.md), rad; euler_rate_rad_s: their rates, rad/s.

        The rotational channel works in the FLU/z-up frames of the cell, where the same attitude
        has the ZYX angles (φ, −θ, −ψ): converted here, once.
        """
        del omega_A
        f, q_LA = _floats(f_A), _floats(q_LA)
        euler = (float(euler_rad[0]), -float(euler_rad[1]), -float(euler_rad[2]))
        rates = (
            float(euler_rate_rad_s[0]),
            -float(euler_rate_rad_s[1]),
            -float(euler_rate_rad_s[2]),
        )
        g_A = quat.rotate(quat.conjugate(q_LA), _GRAVITY_L)
        low = self._low_pass.step([*f, *g_A])[:, 0].tolist()
        f_lp, g_lp = low[:3], low[3:]
        a_lp = (f_lp[0] + g_lp[0], f_lp[1] + g_lp[1], f_lp[2] + g_lp[2])
        if self.config.negative_g_compensation:
            a_lp = compensate_negative_g(a_lp, g_lp, self.config.negative_g_eta)  # (53, 54)
        q_lp = self._tilt.step((a_lp[0] - g_lp[0], a_lp[1] - g_lp[1], a_lp[2] - g_lp[2]))  # (39)
        q_hp, _ = self._rotational.step(euler, rates)
        q = quat.same_hemisphere(quat.multiply(q_hp, q_lp), self._q)  # (52)
        omega = quat.log(quat.multiply(q, quat.conjugate(self._q)))
        self._q = q

        a_A = (f[0] + g_A[0], f[1] + g_A[1], f[2] + g_A[2])
        y = self.translational.step(a_A, q)
        a_W = y[:, 2].tolist()
        f_H = quat.rotate(quat.conjugate(q), (a_W[0], a_W[1], a_W[2] + G0))
        inv_dt = 1.0 / self.dt
        return WashoutOutput(
            p_WH=self.neutral_p_WH + y[:, 0],
            q_WH=np.array(q),
            v_WH=y[:, 1].copy(),
            omega_WH=np.array(omega) * inv_dt,
            f_H=np.array(f_H),
        )
