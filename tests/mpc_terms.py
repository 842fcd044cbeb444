"""For the tests of app/mpc/terms/: a small horizon, random updates, and a term's QP made dense
and unscaled, to check against a dense numpy evaluation of the term's formula."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.mpc.perceived_error import PerceivedError
from app.mpc.terms.base import Horizon, Linearisation, Qp, QpLimits, Term, Update

DT = 0.004
STEP_TICKS = (12, 12, 12, 48, 48)
"""Fine steps, then coarse ones, as the MPC's horizon."""
N_JOINTS = 7
PERCEPTION = PerceivedError()


def limits(rng: np.random.Generator) -> QpLimits:
    q_min = -rng.uniform(0.5, 3.0, N_JOINTS)
    qdd_max = rng.uniform(2.0, 20.0, N_JOINTS)
    return QpLimits(q_min, rng.uniform(0.5, 3.0, N_JOINTS), rng.uniform(0.5, 3.0, N_JOINTS),
                    qdd_max, rng.uniform(50.0, 500.0, N_JOINTS),
                    qdd_max * rng.uniform(0.2, 1.0, N_JOINTS))  # fmt: skip


def horizon(rng: np.random.Generator) -> Horizon:
    return Horizon(STEP_TICKS, DT, limits(rng), PERCEPTION.n_states)


def forces(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 3) forces of 0–15 m/s² in every direction."""
    d = rng.normal(size=(count, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0.0, 15.0, (count, 1))


def update(rng: np.random.Generator, hz: Horizon) -> Update:
    N, n = hz.N, hz.n
    M = rng.normal(size=(N, n, n))
    lin = Linearisation(
        rng.normal(size=(N, 6, n)),
        rng.normal(size=(N, 6, n)),
        rng.normal(size=(N, 6, n)),
        rng.normal(size=(N, 6)),
        rng.normal(size=(N, n, n)) * 100.0,
        rng.normal(size=(N, n, n)) * 10.0,
        M @ np.swapaxes(M, 1, 2) + np.eye(n),
        rng.normal(size=(N, n)) * 10.0,
        rng.normal(size=(N, 3, n)),
        rng.normal(size=(N, 3)),
        rng.normal(size=(N, n)),
        np.hstack([forces(rng, N), rng.normal(size=(N, 3))]),
    )
    r = np.hstack([forces(rng, N), rng.normal(size=(N, 3))])
    return Update(rng.normal(size=n), rng.normal(size=n), rng.normal(size=hz.nf),
                  rng.normal(size=n), lin, r, rng.uniform(0.1, 10.0, 6))  # fmt: skip


@dataclass
class Dense:
    """A QP of `Qp`'s form in the unscaled variables x, dense."""

    hessian: np.ndarray
    """Whole (symmetric)."""
    gradient: np.ndarray
    equality: np.ndarray
    b_eq: np.ndarray
    inequality: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    x_lower: np.ndarray
    x_upper: np.ndarray

    def cost(self, x: np.ndarray) -> float:
        return 0.5 * x @ self.hessian @ x + self.gradient @ x


def dense(hz: Horizon, terms: list[Term], up: Update) -> Dense:
    """The QP of `terms` filled for `up`, unscaled (x = S z)."""
    qp = Qp(hz, terms)
    qp.fill(up)
    inv = 1.0 / hz.scale
    upper = inv[:, None] * qp.hessian.matrix().toarray() * inv[None, :]
    return Dense(
        upper + upper.T - np.diag(np.diag(upper)),
        qp.gradient.ravel().copy(),
        qp.equality.matrix().toarray() * inv[None, :],
        qp.b_eq.copy(),
        qp.inequality.matrix().toarray() * inv[None, :],
        qp.lower.copy(),
        qp.upper.copy(),
        qp.x_lower.ravel().copy(),
        qp.x_upper.ravel().copy(),
    )


def parts(hz: Horizon, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """x's a_k, q_{k+1}, v_{k+1}, ξ_{k+1}, each (N, ·)."""
    stage = x.reshape(hz.N, hz.stage)
    return stage[:, hz.a : hz.q], stage[:, hz.q : hz.v], stage[:, hz.v : hz.xi], stage[:, hz.xi :]


def assert_cost(hz: Horizon, d: Dense, formula, rng: np.random.Generator) -> None:
    """The QP's cost changes by half the formula's change between random points (the QP's ½;
    the constant the QP leaves out cancels)."""
    x0, x1 = rng.normal(size=(2, hz.N * hz.stage))
    got = d.cost(x1) - d.cost(x0)
    want = 0.5 * (formula(*parts(hz, x1)) - formula(*parts(hz, x0)))
    np.testing.assert_allclose(got, want, rtol=1e-9)
