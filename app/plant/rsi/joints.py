"""The joint map, in one place: the model's axes (rail, A1–A6) ↔ the controller's (E1, A1–A6).

The model (app/robot.py) orders `q` as rail (m), A1–A6 (rad); the controller reports and
corrects E1 (the linear track, mm) and A1–A6 (deg). In the project's order, axis i of the
controller's vector `k` (E1 first, then A1–A6) is

    k_i = sign_i · q_i · unit_i + offset_i,     unit = (1000 mm/m, 180/π deg/rad, …)

with `sign_i` = ±1 (+1 where KUKA's positive direction is the model's) and `offset_i` the
controller's reading, in its units, where the model's axis is zero. The model follows KUKA's
zeros and senses for A1–A6 (robot/README.md), so their defaults are +1 and 0; the rail's zero
is the site's (the track's `$ETx_AX` zero), so its offset is the one a site usually sets.
Corrections (differences of `k`) map with sign and unit only: `scale_i = sign_i · unit_i`.
"""

from __future__ import annotations

import math

import numpy as np

AXES = ("E1", "A1", "A2", "A3", "A4", "A5", "A6")
"""The controller's axes in the project's order (the model's rail, then A1–A6)."""
UNITS = np.array([1000.0] + [180.0 / math.pi] * 6)
"""Controller units per model unit: mm/m for E1, deg/rad for A1–A6."""


class JointMap:
    """Model `q` (7,), m and rad, ↔ controller axes `k` (7,), E1 mm then A1–A6 deg.

    Args:
        sign: ±1 per axis (7,), in `AXES` order.
        offset: The controller's reading where the model's axis is zero (7,), mm and deg.
    """

    def __init__(self, sign: tuple[float, ...], offset: tuple[float, ...]) -> None:
        self.scale = np.asarray(sign, dtype=float) * UNITS
        self.offset = np.asarray(offset, dtype=float)

    def to_kuka(self, q: np.ndarray) -> np.ndarray:
        """Controller axes (7,), mm and deg, of the model's `q` (7,), m and rad."""
        return q * self.scale + self.offset

    def to_model(self, k: np.ndarray) -> np.ndarray:
        """Model `q` (7,), m and rad, of the controller axes `k` (7,), mm and deg."""
        return (k - self.offset) / self.scale

    def delta_to_model(self, dk: np.ndarray) -> np.ndarray:
        """A difference of controller axes (7,), mm and deg, as model units (7,), m and rad."""
        return dk / self.scale
