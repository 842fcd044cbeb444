"""Stack the criteria (eq. 35) and solve the constrained least squares (eq. 27) with PIQP.

    min |A Δq − b|²   s.t.   h_l ≤ G Δq ≤ h_u,   lower ≤ Δq ≤ upper                 (eq. 27)

is handed to PIQP's dense interior-point solver as `min ½ zᵀPz + cᵀz` in the scaled variable
`z = Δq / s` (`s = q̇_max ΔT`, so `|z| ≤ 1` at full speed; the torque rows arrive already
divided by `τ_max`): `P = σ SAᵀAS`, `c = −σ SAᵀb`, with `σ` normalising the largest diagonal
of `P` to 1. The solver is set up once and updated each tick with the same dimensions.

After a SOLVED status with no active row, the exact unconstrained minimiser replaces the
interior-point iterate (so it equals `lstsq(A, b)` to rounding). The step is then clipped
into the box (by at most the solver tolerance), which makes the position, speed and
acceleration limits hold exactly.
Every status but SOLVED (MAX_ITER_REACHED, PRIMAL_INFEASIBLE, NUMERICS, …) is a failure.
"""

from __future__ import annotations

import time

import numpy as np
import piqp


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
        self.step = np.zeros(n)
        """Solution `Δq` of the last successful solve, (n,)."""
        self.active_lower = np.zeros(n, dtype=bool)
        self.active_upper = np.zeros(n, dtype=bool)
        self.active_rows = np.zeros(m_g, dtype=bool)
        self.status = piqp.PIQP_UNSOLVED
        self.iterations = 0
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
        AS = A * s
        np.matmul(AS.T, AS, out=self.P)
        sigma = 1.0 / max(float(np.max(np.diag(self.P))), 1e-300)
        self.P *= sigma
        np.matmul(AS.T, b, out=self.c)
        self.c *= -sigma
        np.multiply(G, s, out=self.G)
        self.h_l[:] = h_l
        self.h_u[:] = h_u
        np.divide(lower, s, out=self.x_l)
        np.divide(upper, s, out=self.x_u)
        if self._set_up:
            self._solver.update(
                P=self.P, c=self.c, G=self.G, h_l=self.h_l, h_u=self.h_u, x_l=self.x_l, x_u=self.x_u
            )
        else:
            self._solver.setup(
                self.P, self.c, None, None, self.G, self.h_l, self.h_u, self.x_l, self.x_u
            )
            self._set_up = True
        self.status = self._solver.solve()
        result = self._solver.result
        self.iterations = result.info.iter
        ok = self.status == piqp.PIQP_SOLVED and bool(np.isfinite(result.x).all())
        if ok:
            np.clip(result.x, self.x_l, self.x_u, out=self._z)
            self._find_active(self._z)
            if not (self.active_lower.any() or self.active_upper.any() or self.active_rows.any()):
                self._polish_interior()
            np.multiply(self._z, s, out=self.step)
            np.clip(self.step, lower, upper, out=self.step)
        self.solve_time_us = (time.perf_counter() - t0) * 1e6
        return ok

    def _find_active(self, z: np.ndarray) -> None:
        tol = self.active_tol
        np.less_equal(z - self.x_l, tol, out=self.active_lower)
        np.less_equal(self.x_u - z, tol, out=self.active_upper)
        g = self.G @ z
        self.active_rows[:] = (g - self.h_l <= tol) | (self.h_u - g <= tol)

    def _polish_interior(self) -> None:
        """No row active: the optimum is the unconstrained one, `P z = −c`, solved exactly
        (the interior point stops at its tolerance). Kept only if it stays strictly inside."""
        try:
            z = np.linalg.solve(self.P, -self.c)
        except np.linalg.LinAlgError:
            return
        g = self.G @ z
        inside = (
            (z > self.x_l).all()
            and (z < self.x_u).all()
            and (g > self.h_l).all()
            and (g < self.h_u).all()
        )
        if inside:
            self._z[:] = z
