"""What every planner piece reads in one tick: the commanded state and its model terms."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.planner.model_terms import ModelTerms


@dataclass
class TickState:
    """The planner's own last commanded state (paper: `q^{i-1}`, `Δq^{i-1}`), eq. 4.

    Attributes:
        dt: sample time ΔT, s.
        q: commanded position `q^{i-1}`, (7,), m | rad.
        dq: last commanded step `Δq^{i-1} = q̇^{i-1} ΔT`, (7,), m | rad.
        terms: Pinocchio terms at `(q^{i-1}, q̇^{i-1})`.
    """

    dt: float
    q: np.ndarray
    dq: np.ndarray
    terms: ModelTerms
