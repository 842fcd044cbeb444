"""The fallback of a tick whose QP failed: the step of least torque excess inside the box.

When eq. 27 has no solution, the box `lower ≤ Δq ≤ upper` of the position, speed, acceleration
and hardware-stop limits (eqs. 17–26) is still never empty (the braking step lies in it,
`constraints/hardware_stop.py`); what failed is the torque rows `h_l ≤ G Δq ≤ h_u` of eqs.
12–13 (scaled by 1/τ_max). That happens where the state itself asks more than the drives have:
`τ_aux = N + G − τ_cb` alone past τ_max, more than any acceleration in the box takes back (a
centrifugal load at full speed). Of the steps inside the box this one asks the least of them.

With `t` the torque excess of each joint beyond its bound (in shares of τ_max):

    min  Σ_j t_j²  +  ε² Σ_j ((Δq_j − Δq_brake,j) / (q̈_max,j ΔT²))²
    s.t. G Δq − t ≤ h_u,   G Δq + t ≥ h_l,   t ≥ 0,   lower ≤ Δq ≤ upper

The first sum is the torque excess, the second (ε = 1e-3, a step one q̈_max away weighs as an
excess of 0.1 % of τ_max) picks, of the steps of equal excess, the one nearest the braking step
`Δq_brake` (`core.py`'s module docstring): where the torque rows can be met (the QP failed for
another reason: its iteration cap, numerics) the fallback is the step inside every limit nearest
the braking step; where the braking step itself meets them it is the braking step. The result
is inside the box (it is clipped into it like every QP step) and so inside the proved limits;
its torque exceeds the bound only by what every step inside them would (to the solver's
tolerance and the tie-break).
"""

from __future__ import annotations

import numpy as np

from app.planner.solve import QpSolver

TIE_BREAK = 1e-3
"""ε: the weight of the distance to the braking step against the torque excess, in units of
(one q̈_max of each joint) per (share of τ_max), dimensionless."""


class LeastTorqueExcess:
    """Args:
    scale: `q̇_max ΔT` per joint, the planner's column scaling, (n,), m | rad.
    qdd_max: acceleration limits, (n,), m/s² | rad/s².
    dt: sample time ΔT, s.
    max_iter, eps_abs, active_tol: PIQP's settings (`PlannerConfig`).
    """

    def __init__(self, scale: np.ndarray, qdd_max: np.ndarray, dt: float, max_iter: int,
                 eps_abs: float, active_tol: float) -> None:  # fmt: skip
        n = len(scale)
        self.n = n
        # variables x = (Δq, t); columns scaled by (q̇_max ΔT, 1): t is already a share of τ_max
        self.qp = QpSolver(np.r_[scale, np.ones(n)], 2 * n, max_iter, eps_abs, active_tol)
        weight = TIE_BREAK / (np.asarray(qdd_max, dtype=float) * dt**2)
        self._A = np.diag(np.r_[weight, np.ones(n)])
        self._weight = weight
        self._b = np.zeros(2 * n)
        self._G = np.zeros((2 * n, 2 * n))
        self._G[:n, n:] = -np.eye(n)  # G Δq − t ≤ h_u
        self._G[n:, n:] = np.eye(n)  # G Δq + t ≥ h_l
        self._h_l = np.full(2 * n, -np.inf)
        self._h_u = np.full(2 * n, np.inf)
        self._lower = np.zeros(2 * n)  # t ≥ 0
        self._upper = np.r_[np.zeros(n), np.full(n, np.inf)]

    def step(self, G: np.ndarray, h_l: np.ndarray, h_u: np.ndarray, lower: np.ndarray,
             upper: np.ndarray, braking_step: np.ndarray) -> np.ndarray | None:  # fmt: skip
        """The step `Δq` (n,) of least torque excess inside `lower ≤ Δq ≤ upper` under the rows
        `h_l ≤ G Δq ≤ h_u` (module docstring), or None if PIQP failed on it too."""
        n = self.n
        g = G @ braking_step
        if np.all(g >= h_l) and np.all(g <= h_u):  # the optimum: no excess, no distance
            return braking_step.copy()
        self._b[:n] = self._weight * braking_step
        self._G[:n, :n] = G
        self._G[n:, :n] = G
        self._h_u[:n] = h_u
        self._h_l[n:] = h_l
        self._lower[:n] = lower
        self._upper[:n] = upper
        if not self.qp.solve(self._A, self._b, self._G, self._h_l, self._h_u, self._lower,
                             self._upper):  # fmt: skip
            return None
        return self.qp.step[:n].copy()
