"""Small quaternion maths on plain float sequences, for the washout's per-tick step.

Quaternions are `[w, x, y, z]` (docs/conventions.md), Hamilton product, unit norm; `q_XY` maps Y
coordinates into X. Plain Python floats keep one tick in microseconds (a numpy call on a 4-vector
costs more than the arithmetic); tests check every function against Pinocchio.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Vec = Sequence[float]
IDENTITY = (1.0, 0.0, 0.0, 0.0)


def multiply(a: Vec, b: Vec) -> tuple[float, float, float, float]:
    """Hamilton product a * b (apply b first, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def conjugate(q: Vec) -> tuple[float, float, float, float]:
    """Inverse of a unit quaternion."""
    return (q[0], -q[1], -q[2], -q[3])


def rotate(q: Vec, v: Vec) -> tuple[float, float, float]:
    """R(q) v (eq. 45), without building the matrix: v + 2w (u × v) + 2 u × (u × v)."""
    w, ux, uy, uz = q
    vx, vy, vz = v
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (
        vx + w * tx + uy * tz - uz * ty,
        vy + w * ty + uz * tx - ux * tz,
        vz + w * tz + ux * ty - uy * tx,
    )


def from_axis_angle(axis: Vec, angle: float) -> tuple[float, float, float, float]:
    """[cos(Θ/2), n sin(Θ/2)] (eq. 38) for a unit axis n and an angle Θ in rad."""
    s = math.sin(0.5 * angle)
    return (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


def exp(rotvec: Vec) -> tuple[float, float, float, float]:
    """Quaternion of the rotation vector ρ·s (eqs. 50–51), smooth in ρ for every |ρ|, also > π."""
    x, y, z = rotvec
    rho = math.sqrt(x * x + y * y + z * z)
    half = 0.5 * rho
    # sin(ρ/2)/ρ, with its series below 1e-6 rad (eq. 51's max(ε, ·) without the kink).
    k = math.sin(half) / rho if rho > 1e-6 else 0.5 - rho * rho / 48.0
    return (math.cos(half), x * k, y * k, z * k)


def log(q: Vec) -> tuple[float, float, float]:
    """Rotation vector (rad) of q, angle in [0, π] (the shorter way; q and −q give the same)."""
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(s, w) / s if s > 1e-9 else 2.0
    return (x * k, y * k, z * k)


def angle_between(a: Vec, b: Vec) -> float:
    """Rotation angle (rad, in [0, π]) that takes orientation a to orientation b."""
    w, x, y, z = multiply(conjugate(a), b)
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))  # exact near 0, unlike acos


def same_hemisphere(q: Vec, previous: Vec) -> tuple[float, float, float, float]:
    """q or −q (the same rotation), whichever is nearer previous: keeps a signal free of flips."""
    if q[0] * previous[0] + q[1] * previous[1] + q[2] * previous[2] + q[3] * previous[3] < 0.0:
        return (-q[0], -q[1], -q[2], -q[3])
    return (q[0], q[1], q[2], q[3])


def slerp_arc(a: Vec, b: Vec, fraction: float) -> tuple[float, float, float, float]:
    """Point at `fraction` ∈ [0, 1] of the great arc from a to b as given (b not flipped: if
    a · b < 0 this is the rotation the longer way round)."""
    d = max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]))
    theta = math.acos(d)
    if theta < 1e-9:
        return (b[0], b[1], b[2], b[3])
    sa = math.sin((1.0 - fraction) * theta) / math.sin(theta)
    sb = math.sin(fraction * theta) / math.sin(theta)
    return tuple(sa * ai + sb * bi for ai, bi in zip(a, b, strict=True))  # type: ignore[return-value]


def arc_angle(a: Vec, b: Vec) -> float:
    """Rotation angle (rad, in [0, 2π]) along the great arc from a to b as given (beyond π: the
    longer way round)."""
    d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    return 2.0 * math.acos(max(-1.0, min(1.0, d)))


def felt_vertical(q: Vec) -> tuple[float, float, float]:
    """W's up seen in H for the head orientation q (H into W): the direction of the gravity
    reaction the pilot feels, unit."""
    return rotate(conjugate(q), (0.0, 0.0, 1.0))


def bank(q: Vec) -> float:
    """Roll (rad, in (−π, π]) of H about its own x axis from upright: the angle of W's up in
    H's y–z plane (positive right side down, as the aircraft's bank)."""
    u = felt_vertical(q)
    return math.atan2(u[1], u[2])


def from_euler_zyx(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """q = q_z(yaw) * q_y(pitch) * q_x(roll), aerospace ZYX angles in rad."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    )
