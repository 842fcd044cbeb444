"""Attitude and flight-path geometry without Euler angles: vectors in local NED.

The attitude is JSBSim's direction-cosine matrix `T_l2b` (NED into body FRD); its rows are the
body axes x (nose), y (right wing), z (down through the floor) in NED. The wings' lift acts along
`-z`, the *lift axis*. Every error of the figure laws is an angle between two vectors about a
third, `atan2((a × b)·axis, a·b)`, which is defined at every attitude as long as the axis is not
parallel to both vectors; the only horizon-referenced quantities, `horizon_bank` and
`nose_elevation`, serve the horizon kinds (app/flight/horizon.py) and are documented as undefined
with the nose vertical.
"""

from __future__ import annotations

import math

import numpy as np

UP = np.array([0.0, 0.0, -1.0])
"""Up in NED."""
QUARTER = 0.5 * math.pi
SNAP_RAD = math.radians(10.0)
"""A lift axis within this of a quarter position about a non-vertical line is taken to be there."""
VERTICAL_COS = math.cos(math.radians(10.0))
"""|u·up| above this: the line u is vertical and has no horizon reference."""


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (numpy's cross is slow on single vectors)."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def unit(a: np.ndarray) -> np.ndarray:
    """a / |a|."""
    return a / math.sqrt(float(a @ a))


def perpendicular(a: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The part of `a` perpendicular to the unit vector `axis`."""
    return a - float(a @ axis) * axis


def angle_about(axis: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Signed angle (rad, right-handed about `axis`) that turns `a` onto `b`, both taken
    perpendicular to `axis`, in (-π, π]."""
    return math.atan2(float(cross(a, b) @ axis), float(a @ b - (a @ axis) * (b @ axis)))


def rotated(a: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """`a` (perpendicular to the unit `axis`) turned by `angle` (rad) about `axis`."""
    return math.cos(angle) * a + math.sin(angle) * cross(axis, a)


def lift_axis(tl2b: np.ndarray) -> np.ndarray:
    """The wings' lift direction, body -z, in NED."""
    return -tl2b[2]


def horizon_bank(tl2b: np.ndarray) -> float:
    """The wings' bank against the horizon (right wing down positive, rad), i.e. the rotation
    about the nose from the wings-level attitude; undefined with the nose vertical."""
    return math.atan2(tl2b[1, 2], tl2b[2, 2])


def nose_elevation(tl2b: np.ndarray) -> float:
    """Angle of the nose above the horizon, rad, in [-π/2, π/2]."""
    return math.asin(max(-1.0, min(1.0, -tl2b[0, 2])))


def horizon_reference(u: np.ndarray) -> np.ndarray | None:
    """The wings-level lift direction of a line u (up, perpendicular to u), or None when the line
    is vertical."""
    if abs(float(u @ UP)) > VERTICAL_COS:
        return None
    return unit(perpendicular(UP, u))


def snapped_lift(u: np.ndarray, lift: np.ndarray) -> np.ndarray:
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


def line_of_flight(v_ned: np.ndarray) -> np.ndarray:
    """The line a figure starts on from velocity `v_ned`: its direction, made level when it is
    within `SNAP_RAD` of the horizon."""
    u = unit(v_ned)
    if abs(float(u @ UP)) < math.sin(SNAP_RAD):
        return unit(perpendicular(u, UP))
    return u
