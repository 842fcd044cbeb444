"""Attitude and flight-path geometry without Euler angles: 3-vectors in local NED.

The attitude is JSBSim's direction-cosine matrix `T_l2b` (NED into body FRD); its rows are the
body axes x (nose), y (right wing), z (down through the floor) in NED (`FlightState.axes_ned`).
The wings' lift acts along `-z`, the *lift axis*. Every error of the figure laws is an angle
between two vectors about a third, `atan2((a × b)·axis, a·b)`, defined at every attitude as long
as the axis is not parallel to both vectors; the only horizon-referenced quantities,
`horizon_bank` and `nose_elevation`, serve the horizon kinds (app/flight/horizon.py) and are
undefined, respectively ill-conditioned, with the nose vertical.

Vectors are tuples of three floats: the autopilot runs these a few dozen times per 4 ms tick,
where NumPy's per-call overhead on 3-vectors would cost more than the arithmetic.
"""

from __future__ import annotations

import math

Vec = tuple[float, float, float]
UP: Vec = (0.0, 0.0, -1.0)
"""Up in NED."""
QUARTER = 0.5 * math.pi
SNAP_RAD = math.radians(10.0)
"""A lift axis within this of a quarter position about a non-vertical line is taken to be there;
a line within this of the horizon is taken to be level."""
VERTICAL_COS = math.cos(math.radians(10.0))
"""|u·up| above this: the line u is vertical and has no horizon reference."""


def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def combine(ka: float, a: Vec, kb: float, b: Vec) -> Vec:
    """ka·a + kb·b."""
    return (ka * a[0] + kb * b[0], ka * a[1] + kb * b[1], ka * a[2] + kb * b[2])


def scaled(k: float, a: Vec) -> Vec:
    return (k * a[0], k * a[1], k * a[2])


def norm(a: Vec) -> float:
    return math.sqrt(dot(a, a))


def unit(a: Vec) -> Vec:
    return scaled(1.0 / norm(a), a)


def perpendicular(a: Vec, axis: Vec) -> Vec:
    """The part of `a` perpendicular to the unit vector `axis`."""
    return combine(1.0, a, -dot(a, axis), axis)


def angle_about(axis: Vec, a: Vec, b: Vec) -> float:
    """Signed angle (rad, right-handed about the unit `axis`) that turns `a` onto `b`, both
    taken perpendicular to `axis`, in (-π, π]."""
    return math.atan2(dot(cross(a, b), axis), dot(a, b) - dot(a, axis) * dot(b, axis))


def rotated(a: Vec, axis: Vec, angle: float) -> Vec:
    """`a` (perpendicular to the unit `axis`) turned by `angle` (rad) about `axis`."""
    return combine(math.cos(angle), a, math.sin(angle), cross(axis, a))


def lift_axis(axes: tuple[Vec, Vec, Vec]) -> Vec:
    """The wings' lift direction, body -z, in NED, from the body axes."""
    return scaled(-1.0, axes[2])


def horizon_bank(axes: tuple[Vec, Vec, Vec]) -> float:
    """The wings' bank against the horizon (right wing down positive, rad): the rotation about
    the nose from the wings-level attitude; undefined with the nose vertical."""
    return math.atan2(axes[1][2], axes[2][2])


def nose_elevation(axes: tuple[Vec, Vec, Vec]) -> float:
    """Angle of the nose above the horizon, rad, in [-π/2, π/2]."""
    return math.asin(max(-1.0, min(1.0, -axes[0][2])))


def horizon_reference(u: Vec) -> Vec | None:
    """The wings-level lift direction of a line u (up, perpendicular to u), or None when the line
    is vertical."""
    if abs(dot(u, UP)) > VERTICAL_COS:
        return None
    return unit(perpendicular(UP, u))


def snapped_lift(u: Vec, lift: Vec) -> Vec:
    """The lift direction perpendicular to the line u that a figure starts from: `lift` projected,
    and turned onto the nearest quarter position (wings level, knife edge, inverted) about u when
    it is within `SNAP_RAD` of one and the line has a horizon."""
    lift = unit(perpendicular(lift, u))
    reference = horizon_reference(u)
    if reference is None:
        return lift
    bank = angle_about(u, reference, lift)
    quarter = QUARTER * round(bank / QUARTER)
    return rotated(reference, u, quarter) if abs(bank - quarter) < SNAP_RAD else lift


def line_of_flight(v_ned: Vec) -> Vec:
    """The line a figure starts on from velocity `v_ned`: its direction, made level when it is
    within `SNAP_RAD` of the horizon."""
    u = unit(v_ned)
    if abs(dot(u, UP)) < math.sin(SNAP_RAD):
        return unit(perpendicular(u, UP))
    return u
