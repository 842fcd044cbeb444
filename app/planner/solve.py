"""Stack the criteria (eq. 35) and solve the constrained least squares (eq. 27) with PIQP.

    min |A Δq − b|²   s.t.   h_l ≤ G Δq ≤ h_u,   lower ≤ Δq ≤ upper                 (eq. 27)

is handed to PIQP's dense interior-point solver as `min ½ zᵀPz + cᵀz` in the scaled variable
`z = Δq / s` (`s = q̇_max ΔT`, so `|z| ≤ 1` at full speed; the torque rows arrive already
divided by `τ_max`): `P = σ SAᵀAS`, `c = −σ SAᵀb`, with `σ` normalising the largest diagonal
of `P` to 1.

First the unconstrained minimiser `z_u` (`P z_u = −c`, LU): if every bound and row keeps a
slack above `active_tol` there, `z_u` is the QP's solution (a convex QP whose unconstrained
minimiser is feasible has it as its optimum, with no row active) and PIQP is not called; on
the overhead flight that is most ticks. Else PIQP solves it (set up once, updated each tick
with the same dimensions). After a SOLVED status with no active row, the exact unconstrained
minimiser replaces the interior-point iterate (so it equals `lstsq(A, b)` to rounding). The
step is then clipped into the box (by at most the solver tolerance), which makes the
position, speed and acceleration limits hold exactly.
Every PIQP status but SOLVED (MAX_ITER_REACHED, PRIMAL_INFEASIBLE, NUMERICS, …) is a failure.
"""

from __future__ import annotations

import time

import numpy as np
import piqp
from scipy.linalg.lapack import dgesv


def stack_criteria(criteria, state, A: np.ndarray, b: np.ndarray) -> None:
    """Fill the stacked, weighted `A` (m, 7) and `b` (m,) of eq. 35 from each criterion."""
    row = 0
    for criterion in criteria:
        criterion.compute_rows(state, A[row : row + criterion.size], b[row : row + criterion.size])
        row += criterion.size


class QpSolver:
    """One dense QP of fixed size (n variables, m_g general rows), solved every tick.

    Args:
        scale: column scaling `s` of `Δq = s z`, (n,), m | rad.
        m_g: number of general rows of `G`.
        max_iter: PIQP iteration cap.
        eps_abs: PIQP absolute (and relative) tolerance on the scaled problem.
        active_tol: slack (scaled) below which a row or bound counts as active.
    """

    def __init__(
        self, scale: np.ndarray, m_g: int, max_iter: int, eps_abs: float, active_tol: float
    ) -> None:
        n = len(scale)
        self.n, self.m_g = n, m_g
        self.scale = np.asarray(scale, dtype=float)
        self.active_tol = active_tol
        self._solver = piqp.DenseSolver()
        settings = self._solver.settings
        settings.max_iter = max_iter
        settings.eps_abs = eps_abs
        settings.eps_rel = eps_abs
        settings.verbose = False
        self._set_up = False
        self.P = np.zeros((n, n), order="F")
        self.c = np.zeros(n)
        self.G = np.zeros((m_g, n), order="F")
        self.h_l = np.zeros(m_g)
        self.h_u = np.zeros(m_g)
        self.x_l = np.zeros(n)
        self.x_u = np.zeros(n)
        self._z = np.zeros(n)
        self._z_u = np.zeros(n)
        """The unconstrained minimiser of the last solve (scaled)."""
        self._AS = np.zeros((0, n))
        self._rhs = np.zeros(n)
        # slack of every bound and row at z: [z − x_l, x_u − z, G z − h_l, h_u − G z]
        self._slack = np.zeros(2 * n + 2 * m_g)
        self._at_bound = np.zeros(2 * n + 2 * m_g, dtype=bool)
        self._g = np.zeros(m_g)
        self.step = np.zeros(n)
        """Solution `Δq` of the last successful solve, (n,)."""
        self.active_lower = self._at_bound[:n]
        self.active_upper = self._at_bound[n : 2 * n]
        self.active_rows = np.zeros(m_g, dtype=bool)
        self.any_active = False
        """True if the last successful solve left any bound or row active."""
        self.status = piqp.PIQP_UNSOLVED
        """PIQP's status of its last solve."""
        self.iterations = 0
        """PIQP's iterations in the last solve (0 when the unconstrained minimiser was kept)."""
        self.interior_ticks = 0
        """Solves whose unconstrained minimiser kept every slack: PIQP not called."""
        self.solve_time_us = 0.0

    def solve(
        self,
        A: np.ndarray,
        b: np.ndarray,
        G: np.ndarray,
        h_l: np.ndarray,
        h_u: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> bool:
        """Solve eq. 27 for `Δq`; True on success (then read `step` and the active sets)."""
        t0 = time.perf_counter()
        s = self.scale
        if self._AS.shape != A.shape:
            self._AS = np.zeros(A.shape)
        AS = np.multiply(A, s, out=self._AS)
        np.matmul(AS.T, AS, out=self.P)
        sigma = 1.0 / max(float(self.P.diagonal().max()), 1e-300)
        self.P *= sigma
        np.matmul(AS.T, b, out=self.c)
        self.c *= -sigma
        np.multiply(G, s, out=self.G)
        self.h_l[:] = h_l
        self.h_u[:] = h_u
        np.divide(lower, s, out=self.x_l)
        np.divide(upper, s, out=self.x_u)
        slack = self._unconstrained()
        if slack > self.active_tol:
            self._z[:] = self._z_u
            self.interior_ticks += 1
            self.iterations = 0
            self.any_active = False
            self._at_bound[:] = False
            self.active_rows[:] = False
            ok = True
        else:
            ok = self._solve_piqp(polish=slack > 0.0)
        if ok:
            np.multiply(self._z, s, out=self.step)
            np.minimum(np.maximum(self.step, lower, out=self.step), upper, out=self.step)
        self.solve_time_us = (time.perf_counter() - t0) * 1e6
        return ok

    def _solve_piqp(self, polish: bool) -> bool:
        """PIQP on the scaled problem; True if SOLVED (then `_z` and the active sets are set).
        `polish`: the unconstrained minimiser `_z_u` is strictly inside (every slack > 0; a
        float difference is 0 only between equal numbers), so it replaces an answer with no row
        active (the interior-point iterate stops at its tolerance)."""
        solver = self._solver
        if self._set_up:
            solver.update(
                P=self.P, c=self.c, G=self.G, h_l=self.h_l, h_u=self.h_u, x_l=self.x_l, x_u=self.x_u
            )
        else:
            solver.setup(self.P, self.c, None, None, self.G, self.h_l, self.h_u, self.x_l, self.x_u)
            self._set_up = True
        self.status = solver.solve()
        result = solver.result
        self.iterations = result.info.iter
        x = result.x
        if self.status != piqp.PIQP_SOLVED or not bool(np.isfinite(x).all()):
            return False
        z = self._z
        np.minimum(np.maximum(x, self.x_l, out=z), self.x_u, out=z)  # clip into the box
        self.any_active = self._find_active(z)
        if not self.any_active and polish:
            z[:] = self._z_u
        return True

    def _fill_slack(self, z: np.ndarray) -> np.ndarray:
        """Slack of every bound and row at `z` (scaled), ≥ 0 where feasible."""
        n, m_g, slack = self.n, self.m_g, self._slack
        np.subtract(z, self.x_l, out=slack[:n])
        np.subtract(self.x_u, z, out=slack[n : 2 * n])
        g = np.matmul(self.G, z, out=self._g)
        np.subtract(g, self.h_l, out=slack[2 * n : 2 * n + m_g])
        np.subtract(self.h_u, g, out=slack[2 * n + m_g :])
        return slack

    def _find_active(self, z: np.ndarray) -> bool:
        """Set the active sets at `z`; True if any bound or row is active."""
        at_bound = np.less_equal(self._fill_slack(z), self.active_tol, out=self._at_bound)
        rows = at_bound[2 * self.n :]
        np.logical_or(rows[: self.m_g], rows[self.m_g :], out=self.active_rows)
        return bool(at_bound.any())

    def _unconstrained(self) -> float:
        """Solve `P z_u = −c` exactly into `_z_u` (LU with partial pivoting, LAPACK), once a
        tick; the smallest slack of any bound or row there (scaled), −inf if P is singular."""
        np.negative(self.c, out=self._rhs)
        _, _, z, info = dgesv(self.P, self._rhs)
        if info != 0:
            return -np.inf
        self._z_u[:] = z
        return float(self._fill_slack(z).min())
