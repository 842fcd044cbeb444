"""How the plan's accelerations answer a change of the aircraft cue: ∂a_k/∂d, per update.

The plan is the solution x*(r) of the horizon QP (app/mpc/horizon_qp.py, in PIQP's variables z =
S⁻¹x), `r` (N, 6) the aircraft cue per step. Let the cue differ from the one the plan held by
one offset d (6,) at every step (the fresh cue's difference held on, as the constant preview
holds a cue; an offset fading over 1 s cued better on two of five pilot flights, but its answer
in the first steps was then too small to be the head's first response to a roll step: 12-18
ticks, as without it, docs/planner.md#the-per-tick-answer-to-a-fresh-cue). While the solution's
active set holds (the limits it touches stay the ones it touches, and no others), z* is affine
in d; its derivative solves the KKT system of the QP with the active limits as equalities (the
implicit function theorem on the KKT conditions, as OptNet differentiates a QP layer: Amos and
Kolter 2017):

    [ H   Cᵀ ] [ ∂z/∂d_c ]   [ −(∂H/∂d_c z* + ∂g/∂d_c) ]
    [ C   0  ] [ ∂λ/∂d_c ] = [   (∂b/∂d_c; 0)          ],      C = (A; G_active; I_active)   (1)

one right-hand side per channel c. The derivatives of the Hessian H, the gradient g and the
equality bounds b are what the QP's terms fill differs by when r moves by ε_c in channel c
(ε: 1 % of the channel's perception threshold), over ε_c: every term is affine in r but the
attitude prior's weight, whose false-cue risk is piecewise linear in it
(app/mpc/terms/attitude_prior.py). The active limits' bounds do not depend on r.

A limit is active where its PIQP dual exceeds both its slack and `ACTIVE_DUAL`. The interior
point leaves an inactive limit's dual at 1e-10 … 3e-6 and the active ones' from 1e-3 up, their
slacks under 1e-7 (measured on pilot flights); in between lie limits near, not on, their bound
(a dual of 3e-4 with a slack of 7e-4: counted active, the answer was 23 % off in f_y) and weakly
active ones (dual and slack near zero: counted active, 4-39 % off). Either counts as inactive,
which for a weakly active one is the one-sided derivative of it staying off its bound.

The solve: (1) with every limit in it, so that its pattern is the same every update and QDLDL
(OSQP's LDLᵀ of a quasi-definite matrix) orders it once and then only refactorises: H + δI in
the first block; −δ on the diagonal of an equality or active row (regularisation, δ = 1e-9);
−1/δ on an inactive row's (its multiplier δ·C_i ∂z, nothing: the row drops out). Two steps of
iterative refinement against the system without the δ's of the first two kinds take the
regularisation out again.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import qdldl
from scipy import sparse

from app.mpc.perceived_error import N_CHANNELS
from app.mpc.sparse import csc_index
from app.mpc.terms.base import Qp, Update

ACTIVE_DUAL = 1e-4
"""A limit whose dual exceeds this and its slack is active (module docstring)."""
REGULARISATION = 1e-9
"""δ of the module docstring."""
REFINEMENTS = 2
PERTURBATION = 0.01
"""ε_c over channel c's perception threshold."""


class CueSensitivity:
    """∂a_k/∂d of the solutions of `qp`, eq. (1). Args: qp: the horizon QP; thresholds: (6,)
    the perception thresholds of the channels (the perturbations' scale)."""

    def __init__(self, qp: Qp, thresholds: np.ndarray) -> None:
        self.qp = qp
        self.eps = PERTURBATION * np.asarray(thresholds, float)
        if self.eps.shape != (N_CHANNELS,) or not np.all(self.eps > 0.0):
            raise ValueError(f"thresholds = {thresholds!r}: need {N_CHANNELS} positive numbers")
        H, A, G = qp.hessian.matrix(), qp.equality.matrix(), qp.inequality.matrix()
        self.n, self.m_eq, self.m_in = n, m_eq, m_in = H.shape[0], A.shape[0], G.shape[0]
        m = m_eq + m_in + n
        # the first block: H's pattern and the diagonal (for δI), H's entries and the diagonal's
        # places in it
        hd = (sparse.csc_matrix((np.ones(H.nnz), H.indices, H.indptr), shape=H.shape)
              + sparse.identity(n, format="csc")).tocsc()  # fmt: skip
        hd.sort_indices()
        h_cols = np.repeat(np.arange(n), np.diff(H.indptr))
        self._h_at = csc_index(hd, H.indices, h_cols)
        self._diagonal_at = csc_index(hd, np.arange(n), np.arange(n))

        def ids(block: sparse.csc_matrix, first: int) -> sparse.csc_matrix:
            return sparse.csc_matrix((first + np.arange(block.nnz, dtype=float), block.indices,
                                      block.indptr), shape=block.shape)  # fmt: skip

        # the upper triangle of (1), each entry's value named by its place in `_values`:
        # the first block, A, G, I (the boxes' rows), the diagonal of the rows
        first = np.concatenate([[0], np.cumsum([hd.nnz, A.nnz, G.nnz, n, m])])
        upper = sparse.bmat(
            [
                [ids(hd, first[0]), ids(A, first[1]).T, ids(G, first[2]).T,
                 ids(sparse.identity(n, format="csc"), first[3])],
                [None, ids(sparse.identity(m_eq, format="csc"), first[4]), None, None],
                [None, None, ids(sparse.identity(m_in, format="csc"), first[4] + m_eq), None],
                [None, None, None, ids(sparse.identity(n, format="csc"), first[4] + m_eq + m_in)],
            ],
            format="csc",
        )  # fmt: skip
        self._source = np.rint(upper.data).astype(np.int64)
        self._values = np.zeros(int(first[-1]))
        self._values[first[3] : first[4]] = 1.0
        self._first = first
        self._upper = upper
        self._solver: qdldl.Solver | None = None

    def solve(self, z: np.ndarray, result: object, update: Update) -> np.ndarray:
        """(N·stage, 6) ∂x/∂d (in the QP's unscaled variables x) at the solution `z` of PIQP's
        `result` (its duals and slacks), made from `update`. The QP's values are those of
        `update` again when it returns."""
        qp, n = self.qp, self.n
        H, A, G = qp.hessian.matrix(), qp.equality.matrix(), qp.inequality.matrix()
        f, v = self._first, self._values
        hd = v[f[0] : f[1]]
        hd[:] = 0.0
        hd[self._h_at] = H.data
        v[f[1] : f[2]], v[f[2] : f[3]] = A.data, G.data
        active = np.concatenate([np.ones(self.m_eq, bool), _active(result, ""),
                                 _active(result, "b")])  # fmt: skip
        inactive = np.where(active, 0.0, -1.0 / REGULARISATION)
        rhs = self._right_hand_sides(z, update)
        K = self._upper
        # the system refined against: no δ on H, none on the active rows
        v[f[4] :] = inactive
        exact = sparse.csc_matrix((v[self._source], K.indices, K.indptr), shape=K.shape)
        hd[self._diagonal_at] += REGULARISATION
        v[f[4] :] = np.where(active, -REGULARISATION, inactive)
        K.data[:] = v[self._source]
        if self._solver is None:
            self._solver = qdldl.Solver(K, upper=True)
        else:
            self._solver.update(K, upper=True)
        dx = np.empty((n, N_CHANNELS))
        for c in range(N_CHANNELS):
            sol = self._solver.solve(rhs[:, c])
            for _ in range(REFINEMENTS):
                sol += self._solver.solve(rhs[:, c] - _symmetric_times(exact, sol))
            dx[:, c] = sol[:n]
        return dx * qp.horizon.scale[:, None]

    def _right_hand_sides(self, z: np.ndarray, update: Update) -> np.ndarray:
        """(n + m, 6) the right-hand sides of (1), by the terms' fill with r moved by ε_c."""
        qp, eps = self.qp, self.eps
        base_g = _symmetric_times(qp.hessian.matrix(), z) + qp.scaled_gradient()
        base_b = qp.b_eq.copy()
        rhs = np.zeros((len(self._upper.indptr) - 1, N_CHANNELS))
        for c in range(N_CHANNELS):
            r = update.r.copy()
            r[:, c] += eps[c]
            qp.fill(dataclasses.replace(update, r=r))
            g = _symmetric_times(qp.hessian.matrix(), z) + qp.scaled_gradient()
            rhs[: self.n, c] = -(g - base_g) / eps[c]
            rhs[self.n : self.n + self.m_eq, c] = (qp.b_eq - base_b) / eps[c]
        qp.fill(update)
        return rhs


def _symmetric_times(upper: sparse.csc_matrix, x: np.ndarray) -> np.ndarray:
    """`S x` for the symmetric S whose upper triangle is `upper` (as PIQP and QDLDL keep it)."""
    return upper @ x + upper.T @ x - upper.diagonal() * x


def _active(result: object, kind: str) -> np.ndarray:
    """Which limits of PIQP's `result` are active: its inequality rows (`kind` "") or its boxes
    ("b"), either side (module docstring)."""
    sides = []
    for side in ("l", "u"):
        dual = getattr(result, f"z_{kind}{side}")
        slack = getattr(result, f"s_{kind}{side}")
        sides.append(dual > np.maximum(slack, ACTIVE_DUAL))
    return sides[0] | sides[1]
