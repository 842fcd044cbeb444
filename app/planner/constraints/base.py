"""Base classes of the planner's constraints (paper section III), pink `limits` style.

Every constraint bounds the joint step `Δq^i` (m | rad) of one tick. Two kinds:

- `BoxLimit`: rows `G = ±I` of `G Δq ≥ h`, given as bounds `lower ≤ Δq ≤ upper` (PIQP takes
  them as its `x_l, x_u`); speed, acceleration, position and hardware stops are of this kind.
- `RowLimit`: general rows `h_l ≤ G Δq ≤ h_u` (the pair `G Δq ≥ h_l`, `−G Δq ≥ −h_u`); the
  torque limits are of this kind.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from app.planner.state import TickState


class BoxLimit(ABC):
    """Bounds on `Δq`. `name` labels its rows in `PlannerOutput.active_constraints`."""

    name: str

    @abstractmethod
    def compute_bounds(self, state: TickState, lower: np.ndarray, upper: np.ndarray) -> None:
        """Write this limit's bounds on `Δq^i` into `lower`, `upper` (7,), m | rad."""


class RowLimit(ABC):
    """General rows `h_l ≤ G Δq ≤ h_u`; `size` rows, labelled `name[k]`."""

    name: str
    size: int

    @abstractmethod
    def compute_rows(
        self, state: TickState, G: np.ndarray, h_l: np.ndarray, h_u: np.ndarray
    ) -> None:
        """Write this limit's rows into `G` (size, 7), `h_l`, `h_u` (size,)."""
