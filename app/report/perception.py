"""Vestibular perception: what a pilot perceives of a specific force and an angular velocity.

Motion cueing is judged by what the vestibular system makes of the motion, not by the raw
signals (docs/fidelity.md, "Perception"). Both the aircraft cue (f_A, ω_A) and the head IMU of
the cell (f_H, ω_H) go through the same model, channel by channel, in the head frame (FLU):

Semicircular canals, per rotation axis (roll x, pitch y, yaw z), angular velocity → perceived
angular velocity (Reid & Nahon 1985, after Zacharias 1978):

    ω̂/ω = τ_L τ_a s² / ((1 + τ_a s)(1 + τ_L s)(1 + τ_S s))

with τ_L = 6.1 / 5.3 / 10.2 s (roll / pitch / yaw), τ_S = 0.1 s, τ_a = 30 s (adaptation). Unit
gain between 1/τ_L and 1/τ_S; a sustained rate is no longer felt after some τ_L.

Otoliths, per axis, specific force → perceived specific force (Young & Meiry 1968, as used by
Reid & Nahon 1985):

    f̂/f = K (1 + τ_a s) / ((1 + τ_L s)(1 + τ_S s))

with K = 0.4, τ_a = 13.2 s, τ_L = 5.33 s, τ_S = 0.66 s: gain K at DC, K τ_a / τ_L ≈ 1 between
1/τ_L and 1/τ_S (0.19 … 1.5 rad/s), falling above.

Thresholds of perception, in the channel's unit, for the perceived signals: specific force
x 0.063, y 0.057 m/s² (Benson et al. 1986), z 0.154 m/s²; rotation 2°/s about every axis (Benson
et al. 1989). Each transfer function is discretised at ΔT with the bilinear (Tustin) transform
(scipy.signal) and run over whole signals with `lfilter`, from the steady state of the first
sample (a run starts in steady flight, not from rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

CHANNELS = ("f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z")
"""The six perceived channels: specific force (m/s²) and angular velocity (rad/s), FLU."""


@dataclass(frozen=True)
class Canal:
    """Semicircular canal of one rotation axis; time constants in s."""

    tau_l_s: float
    """Long time constant τ_L (cupula-endolymph), s."""
    tau_s_s: float = 0.1
    """Short time constant τ_S, s."""
    tau_a_s: float = 30.0
    """Adaptation time constant τ_a, s."""

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) of τ_L τ_a s² / ((1 + τ_a s)(1 + τ_L s)(1 + τ_S s))."""
        den = np.polymul(np.polymul([self.tau_a_s, 1.0], [self.tau_l_s, 1.0]), [self.tau_s_s, 1.0])
        return np.array([self.tau_l_s * self.tau_a_s, 0.0, 0.0]), den


@dataclass(frozen=True)
class Otolith:
    """Otolith organ of one axis of specific force; time constants in s."""

    gain: float = 0.4
    """DC gain K, dimensionless."""
    tau_a_s: float = 13.2
    """Lead time constant τ_a, s."""
    tau_l_s: float = 5.33
    """Long time constant τ_L, s."""
    tau_s_s: float = 0.66
    """Short time constant τ_S, s."""

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) of K (1 + τ_a s) / ((1 + τ_L s)(1 + τ_S s))."""
        num = self.gain * np.array([self.tau_a_s, 1.0])
        return num, np.polymul([self.tau_l_s, 1.0], [self.tau_s_s, 1.0])


CANALS = (Canal(6.1), Canal(5.3), Canal(10.2))
"""Roll, pitch and yaw canals (Reid & Nahon 1985)."""
OTOLITH = Otolith()
"""The otolith of every axis (Young & Meiry 1968)."""
THRESHOLDS = (0.063, 0.057, 0.154, math.radians(2.0), math.radians(2.0), math.radians(2.0))
"""Perception threshold per channel of `CHANNELS`: m/s² (Benson et al. 1986) and rad/s (2°/s,
Benson et al. 1989)."""


class VestibularModel:
    """The six channels' transfer functions, discretised at `dt` (s)."""

    def __init__(
        self, dt: float, canals: tuple[Canal, Canal, Canal] = CANALS, otolith: Otolith = OTOLITH
    ) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"perception sample time dt = {dt!r} s, expected a positive number")
        self.dt = dt
        self.continuous = (otolith.transfer_function(),) * 3 + tuple(
            c.transfer_function() for c in canals
        )
        """(num, den) of each channel of `CHANNELS`, in s."""
        self.discrete = tuple(_tustin(num, den, dt) for num, den in self.continuous)
        """(b, a) of each channel, in z⁻¹, for `scipy.signal.lfilter`."""

    def perceive(self, specific_force: np.ndarray, angular_velocity: np.ndarray) -> np.ndarray:
        """Perceived signals (n, 6), columns `CHANNELS`, of a specific force (n, 3) in m/s² and an
        angular velocity (n, 3) in rad/s sampled at `dt`, from the steady state of sample 0."""
        x = np.hstack([np.asarray(specific_force, float), np.asarray(angular_velocity, float)])
        out = np.empty_like(x)
        for i, (b, a) in enumerate(self.discrete):
            if len(x):
                out[:, i], _ = signal.lfilter(b, a, x[:, i], zi=signal.lfilter_zi(b, a) * x[0, i])
        return out

    def perceive_pair(
        self, aircraft: np.ndarray, delivered: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The aircraft's and the delivered cue, each (n, 6) as [f, ω] in `CHANNELS` order,
        as perceived (`perceive`)."""
        return (
            self.perceive(aircraft[:, :3], aircraft[:, 3:]),
            self.perceive(delivered[:, :3], delivered[:, 3:]),
        )


def total_error(rms_errors: np.ndarray) -> float:
    """The mean over the six channels of perceived RMS error / the channel's threshold
    (`THRESHOLDS`), dimensionless: 1 means the perceived error is at the threshold."""
    return float(np.mean(np.asarray(rms_errors, float) / np.array(THRESHOLDS)))


def _tustin(num: np.ndarray, den: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    b, a, _ = signal.cont2discrete((num, den), dt, method="bilinear")
    return np.ravel(b), np.asarray(a, float)
