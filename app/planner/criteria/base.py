"""Base class of the planner's criteria (paper section IV), pink `tasks` style.

Every criterion returns `size` rows of the least-squares objective `|A Δq − b|²` (eq. 27),
already weighted (eq. 35); `solve.stack_criteria` stacks them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from app.planner.state import TickState


class Criterion(ABC):
    """`size` weighted rows of `A` (size, 7) and `b` (size,); `name` for diagnostics."""

    name: str
    size: int

    @abstractmethod
    def compute_rows(self, state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        """Write this criterion's rows into `A` and `b` (views into the stacked arrays)."""
