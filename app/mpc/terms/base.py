"""The horizon QP's layout, what its terms are given, and the sparse QP they make together.

Nodes `t_{k+1} = t_k + h_k`, k = 0 … N−1. The variables stage by stage, stage k holding
`[a_k, q_{k+1}, v_{k+1}, ξ_{k+1}]` (n, n, n, n_ξ: the step's joint acceleration, the next node's
joint position and speed, its perception state), scaled `x = S z` by the acceleration limit,
half the joint range and the speed limit (ξ unscaled; PIQP solves for z). The first node is
given: `q_0`, and `v_0 = w_0 + a_0 ΔT/2` from the per-tick planner's mean speed `w_0` over the
last tick (`Horizon.v0_per_a0`, app/mpc/horizon_qp.py).

The QP, in `x` (PIQP's form, in the names of `Qp`):

    minimise    ½ xᵀ · hessian · x + gradient · x
    subject to  equality · x = b_eq,   lower ≤ inequality · x ≤ upper,   x_lower ≤ x ≤ x_upper

Each term (one module each in this package, as the tasks and limits of mink and pink return
their pieces of an IK QP) declares its blocks of the three matrices and its constant values
once (`Term.declare`) and fills what changes every update (`Term.fill`). A cost's blocks may
share entries with another's: `hessian` and `gradient` hold their sum, added in the order the
terms are listed (app/mpc/horizon_qp.py `horizon_terms`). A constraint's rows are its own: each
term that has some asks for a number per stage (`equality_rows`, `inequality_rows`) and is
given where they lie (`Rows`), the rows of stage k next to each other in the order of the terms;
it writes their bounds (`b_eq`, or `lower` and `upper`) itself. A cost adds half the formula of
its module docstring (the QP's ½).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.mpc.sparse import BlockPattern


@dataclass(frozen=True)
class QpLimits:
    """What the plan must stay inside, each (7,), SI; already less the planner's reserves."""

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    tau_max: np.ndarray
    qdd_brake: np.ndarray

    @property
    def half_range(self) -> np.ndarray:
        """Half each joint's range, m | rad: its position's natural scale."""
        return 0.5 * (self.q_max - self.q_min)


@dataclass
class Linearisation:
    """The predicted trajectory's terms per step k = 0 … N−1 (app/mpc/horizon_qp.py): the head
    cue `y_k ≈ C^q_k q_k + C^v_k v_k + C^a_k a_k + c_k`, the motor torque `τ_k ≈ T^q_k q_k +
    T^v_k v_k + T^a_k a_k + t_k` (both at the step's middle, in its start node and acceleration:
    app/mpc/core.py `_linearise`) and the rest."""

    Cq: np.ndarray
    """(N, 6, 7)"""
    Cv: np.ndarray
    """(N, 6, 7)"""
    Ca: np.ndarray
    """(N, 6, 7)"""
    c: np.ndarray
    """(N, 6)"""
    Tq: np.ndarray
    """(N, 7, 7)"""
    Tv: np.ndarray
    """(N, 7, 7)"""
    Ta: np.ndarray
    """(N, 7, 7)"""
    t: np.ndarray
    """(N, 7)"""
    E: np.ndarray
    """(N, 3, 7) ∂e/∂q of the attitude error at node k + 1 (app/mpc/head_cue.py)."""
    e: np.ndarray
    """(N, 3) the attitude error there, at the predicted q̄_{k+1}, rad."""
    q_node: np.ndarray
    """(N, 7) q̄_{k+1}."""
    y: np.ndarray
    """(N, 6) the head cue on the predicted trajectory at step k's middle."""

    @classmethod
    def zeros(cls, horizon_steps: int, n: int) -> Linearisation:
        N = horizon_steps
        return cls(
            np.zeros((N, 6, n)),
            np.zeros((N, 6, n)),
            np.zeros((N, 6, n)),
            np.zeros((N, 6)),
            np.zeros((N, n, n)),
            np.zeros((N, n, n)),
            np.zeros((N, n, n)),
            np.zeros((N, n)),
            np.zeros((N, 3, n)),
            np.zeros((N, 3)),
            np.zeros((N, n)),
            np.zeros((N, 6)),
        )


@dataclass
class Update:
    """What one update plans from (`HorizonQp.solve`)."""

    q0: np.ndarray
    """(7,) q_0."""
    w0: np.ndarray
    """(7,) w_0, the mean speed over the tick before node 0."""
    xi0: np.ndarray
    """(15,) ξ_0."""
    a_prev: np.ndarray
    """(7,) a_{−1}, the previous plan's acceleration at node 0."""
    lin: Linearisation
    r: np.ndarray
    """(N, 6) the aircraft cue per step."""
    channel_weights: np.ndarray
    """(6,) each channel's perceived-error weight W_p,c this update, 1/threshold²."""


class Horizon:
    """The steps and the variables' layout (module docstring).

    Args:
        step_ticks: ticks of each of the N steps.
        dt: base period ΔT, s.
        limits: the joint limits (their number n; the variables' scale).
        nf: perception states n_ξ.
    """

    def __init__(self, step_ticks: tuple[int, ...], dt: float, limits: QpLimits, nf: int) -> None:
        self.N = N = len(step_ticks)
        self.n = n = len(limits.q_min)
        self.nf = nf
        self.h = np.array(step_ticks) * dt
        """(N,) h_k, s."""
        self.v0_per_a0 = 0.5 * dt
        """∂v_0/∂a_0 = ΔT/2, s: the first step extended one tick back passes through the
        planner's previous position (app/mpc/plan.py)."""
        self.stage = 3 * n + nf
        """Variables per stage."""
        self.a, self.q, self.v, self.xi = 0, n, 2 * n, 3 * n
        """Offsets of a_k, q_{k+1}, v_{k+1}, ξ_{k+1} in stage k."""
        per_stage = [limits.qdd_max, limits.half_range, limits.qd_max, np.ones(nf)]
        self.scale = np.tile(np.concatenate(per_stage), N)
        """(N · stage,) S."""

    def col(self, part: int, k: int) -> int:
        """The column of the first variable of `part` (an offset) in stage k."""
        return k * self.stage + part


@dataclass(frozen=True)
class Rows:
    """A term's constraint rows: `count` in each stage, from `offset` in its `stride` rows."""

    offset: int
    count: int
    stride: int

    def at(self, k: int) -> int:
        """The first of them in stage k."""
        return k * self.stride + self.offset

    def of(self, bounds: np.ndarray) -> np.ndarray:
        """Their entries of a bounds vector, a view (N, count)."""
        return bounds.reshape(-1, self.stride)[:, self.offset : self.offset + self.count]


class Term:
    """One cost term or limit of the horizon QP (module docstring)."""

    equality_rows = 0
    """Rows of `Qp.equality` per stage (a term has rows of one kind at most)."""
    inequality_rows = 0
    """Rows of `Qp.inequality` per stage."""

    def declare(self, qp: Qp, rows: Rows) -> None:
        """Add its blocks to the patterns and write its constant values; `rows`: its own."""
        raise NotImplementedError

    def fill(self, qp: Qp, update: Update) -> None:
        """Write what changes each update (nothing, by default)."""


class Qp:
    """The sparse QP `terms` make over `horizon` (module docstring). The terms write everything
    in `x`; the patterns' `matrix()` are in `z` (scaled by S at `build`), and so are
    `scaled_gradient` and `scaled_boxes`; the rows' bounds are the same in both."""

    def __init__(self, horizon: Horizon, terms: list[Term]) -> None:
        both = [t for t in terms if t.equality_rows and t.inequality_rows]
        if both:
            raise ValueError(f"{both}: a term has rows of one kind at most")
        N, stage = horizon.N, horizon.stage
        n_eq = sum(t.equality_rows for t in terms)
        n_in = sum(t.inequality_rows for t in terms)
        self.horizon = horizon
        self.terms = terms
        self.hessian = BlockPattern(N * stage, N * stage, upper=True)
        self.equality = BlockPattern(N * n_eq, N * stage)
        self.inequality = BlockPattern(N * n_in, N * stage)
        self.gradient = np.zeros((N, stage))
        self.b_eq = np.zeros(N * n_eq)
        self.lower = np.zeros(N * n_in)
        self.upper = np.zeros(N * n_in)
        self.x_lower = np.full((N, stage), -np.inf)
        self.x_upper = np.full((N, stage), np.inf)
        at_eq = at_in = 0
        for t in terms:
            if t.inequality_rows:
                t.declare(self, Rows(at_in, t.inequality_rows, n_in))
            else:
                t.declare(self, Rows(at_eq, t.equality_rows, n_eq))
            at_eq += t.equality_rows
            at_in += t.inequality_rows
        s = horizon.scale
        self.hessian.build(row_scale=s, col_scale=s)
        self.equality.build(col_scale=s)
        self.inequality.build(col_scale=s)

    def fill(self, update: Update) -> None:
        """Every term's values of this update (the costs' gradients summed from zero)."""
        self.gradient[:] = 0.0
        for t in self.terms:
            t.fill(self, update)

    def scaled_gradient(self) -> np.ndarray:
        """The gradient in z: `S · gradient`."""
        return self.gradient.ravel() * self.horizon.scale

    def scaled_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The variables' bounds in z: `S⁻¹ x_lower`, `S⁻¹ x_upper`."""
        s = self.horizon.scale
        return self.x_lower.ravel() / s, self.x_upper.ravel() / s
