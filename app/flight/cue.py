"""The cue: what the pilot feels, in the project's frames (docs/conventions.md#frames-units-signs).

From JSBSim's FRD body axes over NED to `A` (FLU at the eye point) over `L` (north, west, up),
with `S = diag(1, -1, -1)`:

    f_A = S · a_pilot_FRD             (accelerometer sign: level flight f_A = (0, 0, +g))
    ω_A = S · (p, q, r) = (p, -q, -r)  ω̇_A = S · (ṗ, q̇, ṙ)
    R_LA = S · T_l2bᵀ · S              (T_l2b: JSBSim's NED → FRD matrix)
    p_L = S · p_NED                    (position relative to the start)

S is a half turn about x, so in quaternions `q_LA = (w, x, -y, -z)` of `q_NED,FRD`, the usual
aircraft quaternion `q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)`. The Euler angles and rates of the cue are the
conventional aircraft ones (roll φ right wing down, pitch θ nose up, heading ψ clockwise from
north: the ZYX angles of FRD in NED), as JSBSim reports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.flight.model import FlightState

"""Standard gravity, m/s² (load factors in g)."""
_S = np.array([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CueSample:
    """One cue, the fields of app.messages.Cue without the header (SI; docs/conventions.md)."""

    f_A: np.ndarray
    """Specific force at the eye point in A, m/s² (3,)."""
    omega_A: np.ndarray
    """Angular velocity of A relative to inertial space, in A, rad/s (3,)."""
    omega_dot_A: np.ndarray
    """Angular acceleration in A, rad/s² (3,)."""
    q_LA: np.ndarray
    """Attitude, A into L, [w, x, y, z] (4,)."""
    euler_rad: np.ndarray
    """Roll φ, pitch θ, heading ψ, rad (3,) (see the module docstring)."""
    euler_rate_rad_s: np.ndarray
    """φ̇, θ̇, ψ̇, rad/s (3,)."""
    altitude_m: float
    """Altitude above sea level, m."""
    airspeed_mps: float
    """True airspeed, m/s."""
    load_factor: float
    """n_z at the centre of gravity, g, positive into the seat."""
    phase: str
    """Name of the maneuver segment being flown ("<figure>: <segment>" within a figure)."""
    position_L: np.ndarray
    """Position of the centre of gravity in L relative to where it started, m (3,)."""


def quaternion_la(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """`q_LA` [w, x, y, z] from the aircraft Euler angles φ, θ, ψ (rad)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    w = cy * cp * cr + sy * sp * sr  # q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ): NED → FRD
    x = cy * cp * sr - sy * sp * cr
    y = cy * sp * cr + sy * cp * sr
    z = sy * cp * cr - cy * sp * sr
    return np.array([w, x, -y, -z])  # conjugated by the half turn S about x


def rotation_la(tl2b: np.ndarray) -> np.ndarray:
    """`R_LA` (A coordinates into L) from JSBSim's NED → FRD matrix T_l2b."""
    return _S[:, None] * tl2b.T * _S[None, :]


def cue_from_state(state: FlightState, phase: str) -> CueSample:
    """The cue of one JSBSim state (fresh arrays: the sample may be kept)."""
    phi, theta, psi = state.euler_rad
    return CueSample(
        f_A=state.a_pilot_frd * _S,
        omega_A=state.pqr_frd * _S,
        omega_dot_A=state.pqr_dot_frd * _S,
        q_LA=quaternion_la(phi, theta, psi),
        euler_rad=state.euler_rad.copy(),
        euler_rate_rad_s=state.euler_rate_rad_s.copy(),
        altitude_m=state.altitude_m,
        airspeed_mps=state.airspeed_mps,
        load_factor=state.load_factor,
        phase=phase,
        position_L=np.array(state.position_ned_m) * _S,
    )
