"""Rotational channel (paper section V-D, eqs. 49–51): aircraft Euler rates → Q_HP.

The Euler rates (φ̇, θ̇, ψ̇) are scaled by K_rot, limited by a sigmoid on their vector and
high-passed (first order, ω_HP, complementary to the tilt low-pass). Eq. 49 turns them into an
angular velocity in W,

    ω_HP = ψ̇ e_z + R_z(ψ_c) θ̇ e_y + R_z(ψ_c) R_y(θ) φ̇ e_x               (49)

with θ the aircraft's pitch and ψ_c = ∫ψ̇_HP dt the cell's washed-out heading (the paper writes
the aircraft's yaw; the cell's keeps the channel independent of the aircraft's heading, the
neutral cell faces +x whatever the aircraft flies). Q_HP = exp(∫ω_HP dt) (eqs. 50–51).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.filters import LinearFilter, high_pass_first_order, sigmoid_limit


class RotationalChannel:
    """Q_HP (H into W) and ω_HP (rad/s, in W) from the aircraft's Euler angles and rates."""

    def __init__(self, config: WashoutConfig, dt: float) -> None:
        num, den = high_pass_first_order(config.omega_hp_rad_s)
        self._filter = LinearFilter(num, den, dt, channels=3)
        self._k_rot = config.k_rot
        self._limit = config.rate_limit_rad_s
        self._dt = dt
        self.reset()

    def reset(self) -> None:
        self._filter.reset()
        self._rotvec = [0.0, 0.0, 0.0]
        self._heading = 0.0

    def step(
        self, euler_rad: Sequence[float], euler_rate_rad_s: Sequence[float]
    ) -> tuple[tuple[float, float, float, float], tuple[float, float, float]]:
        """(Q_HP, ω_HP) for ZYX angles (roll, pitch, yaw) in rad and their rates in rad/s."""
        k = self._k_rot
        rates = sigmoid_limit(
            (k * euler_rate_rad_s[0], k * euler_rate_rad_s[1], k * euler_rate_rad_s[2]),
            self._limit,
        )
        hp = self._filter.step(rates)[:, 0].tolist()
        roll_rate, pitch_rate, yaw_rate = hp
        cp, sp = math.cos(euler_rad[1]), math.sin(euler_rad[1])
        ch, sh = math.cos(self._heading), math.sin(self._heading)
        omega = (  # (49)
            -sh * pitch_rate + ch * cp * roll_rate,
            ch * pitch_rate + sh * cp * roll_rate,
            yaw_rate - sp * roll_rate,
        )
        dt = self._dt
        r = self._rotvec
        r[0] += omega[0] * dt
        r[1] += omega[1] * dt
        r[2] += omega[2] * dt
        self._heading += yaw_rate * dt
        return quat.exp(r), omega  # (50, 51)
