"""The motor torques within their limits at every step, linearised about the predicted state.

The torque the step's acceleration asks for (eqs. 12–13, app/planner/model_terms.py),
`τ = M(q) q̈ + τ_aux(q, q̇)` (`τ_aux = N + G − τ_cb`), at step k's middle, linearised about the
predicted trajectory there in all three of q, q̇ and q̈ (Pinocchio's RNEA derivatives,
app/robot.py `motor_torque_derivatives`) and mapped onto the step's start node and acceleration
as the head cue is (app/mpc/core.py `_linearise`): `τ_k ≈ T^q_k q_k + T^v_k v_k + T^a_k a_k +
t_k`. Within the motors' `τ_max` (less the torque margin):

    −τ_max ≤ T^q_k q_k + T^v_k v_k + T^a_k a_k + t_k ≤ τ_max                    (1)

In step 0, `q_0` is given and `v_0 = w_0 + a_0 ΔT/2` (`Horizon.v0_per_a0`):

    −τ_max − T^q_0 q_0 − T^v_0 w_0 − t_0 ≤ (T^a_0 + T^v_0 ΔT/2) a_0 ≤ τ_max − …          (2)

Rows per stage: n, each divided by its joint's τ_max (the rows in units of the limit). With the
speed's and the position's parts (the Coriolis, centrifugal and gravity torques' change along
the plan), a plan that keeps a joint fast does not count on the torque its state had before:
with `M` and `τ_aux` held at the predicted state alone, the MPC led the robot into states where
no step met the torque rows (docs/planner.md#limits-what-is-proved-and-what-is-tested).
"""

from __future__ import annotations

import numpy as np

from app.mpc.terms.base import Horizon, Qp, Rows, Term, Update


class TorqueLimit(Term):
    """Eqs. (1)–(2). `tau_max`: τ_max (n,) > 0, N | N·m."""

    def __init__(self, horizon: Horizon, tau_max: np.ndarray) -> None:
        if np.any(np.asarray(tau_max) <= 0.0):
            raise ValueError(f"tau_max = {tau_max}: need τ_max > 0")
        self.horizon = horizon
        self.tau_max = tau_max
        self.inequality_rows = horizon.n

    def declare(self, qp: Qp, rows: Rows) -> None:
        hz, n = self.horizon, self.horizon.n
        stages, later = range(hz.N), range(1, hz.N)
        self.rows = rows
        qp.inequality.add("torque", [(rows.at(k), hz.col(hz.a, k)) for k in stages], (n, n))
        qp.inequality.add("torque_q", [(rows.at(k), hz.col(hz.q, k - 1)) for k in later], (n, n))
        qp.inequality.add("torque_v", [(rows.at(k), hz.col(hz.v, k - 1)) for k in later], (n, n))

    def fill(self, qp: Qp, update: Update) -> None:
        tau, lin = self.tau_max[:, None], update.lin
        Ta = lin.Ta.copy()
        Ta[0] += self.horizon.v0_per_a0 * lin.Tv[0]  # (2)
        qp.inequality.set("torque", Ta / tau)  # (1)
        qp.inequality.set("torque_q", lin.Tq[1:] / tau)
        qp.inequality.set("torque_v", lin.Tv[1:] / tau)
        t = lin.t.copy()
        t[0] += lin.Tq[0] @ update.q0 + lin.Tv[0] @ update.w0
        self.rows.of(qp.lower)[:] = (-self.tau_max - t) / self.tau_max
        self.rows.of(qp.upper)[:] = (self.tau_max - t) / self.tau_max
