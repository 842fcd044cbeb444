"""A plan of the MPC: a joint trajectory, piecewise quadratic, on the tick grid.

A plan is its initial state `(q0, qd0)` and one acceleration per step, `qdd[m]` (what the bus
carries, `messages.MpcPlan`); its nodes follow by the double integrator, the same arithmetic
wherever a plan is read. Step m lasts `step_ticks[m]` ticks, so node m (m = 0 … N) lies at tick
`start_tick + Σ_{l<m} step_ticks[l]`; at `τ` seconds into step m

    q(τ) = q[m] + qd[m] τ + qdd[m] τ²/2,     q̇(τ) = qd[m] + qdd[m] τ.

Before node 0 the first step's polynomial is extended backward (the per-tick planner's tracking
law reads the plan two ticks back, app/planner/criteria/joint_tracking.py); after node N the
plan has ended. An empty plan (no nodes) tells the planner to brake.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.messages import plan_disagreement
from app.mpc.fresh_cue import FreshCueAnswer


@dataclass(frozen=True)
class Plan:
    index: int
    """i: used for ticks (i·U, (i+1)·U] of the update period U (docs/planner.md#mpc)."""
    start_tick: int
    """Tick of node 0."""
    step_ticks: tuple[int, ...]
    """Ticks of each step (N)."""
    dt: float
    """Base period ΔT, s."""
    q0: np.ndarray
    """(7,) position at node 0, m | rad."""
    qd0: np.ndarray
    """(7,) speed at node 0."""
    qdd: np.ndarray
    """(N, 7) step accelerations (N = 0: the empty plan)."""
    cue_ahead: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    """(K, 6) the aircraft cue (f_A, ω_A) the plan was made for at ticks start_tick + 1 … + K,
    as far as `cue_answer` reaches (none: no per-tick answer, app/mpc/fresh_cue.py)."""
    cue_answer: np.ndarray = field(default_factory=lambda: np.zeros((0, 7, 6)))
    """(M, 7, 6) ∂qdd[m]/∂d of the first M steps: their accelerations per offset d of the
    aircraft cue (app/mpc/cue_sensitivity.py)."""
    q: np.ndarray = field(init=False, repr=False)
    """(N+1, 7) node positions."""
    qd: np.ndarray = field(init=False, repr=False)
    """(N+1, 7) node speeds."""
    offsets: np.ndarray = field(init=False, repr=False)
    """(N+1,) ticks from node 0 to each node."""

    def __post_init__(self) -> None:
        ticks = np.asarray(self.step_ticks, dtype=np.int64)
        object.__setattr__(self, "step_ticks", tuple(ticks.tolist()))
        object.__setattr__(self, "offsets", np.concatenate([[0], np.cumsum(ticks)]))
        n = len(self.q0)
        qdd = np.asarray(self.qdd, dtype=float).reshape(-1, n)
        cue_ahead = np.asarray(self.cue_ahead, float).reshape(-1, 6)
        rows = np.asarray(self.cue_answer, float).reshape(-1, 6)
        why = plan_disagreement(self.step_ticks, len(qdd), len(rows), len(cue_ahead))
        if why is not None:
            raise ValueError(f"plan {self.index}: {why}")
        answer = rows.reshape(-1, n, 6)
        h = (ticks * self.dt)[:, None]
        qd = np.vstack([self.qd0, h * qdd]).cumsum(axis=0)
        q = np.vstack([self.q0, h * qd[:-1] + 0.5 * h * h * qdd]).cumsum(axis=0)
        object.__setattr__(self, "qdd", qdd)
        object.__setattr__(self, "cue_ahead", cue_ahead)
        object.__setattr__(self, "cue_answer", answer)
        object.__setattr__(self, "qd", qd if len(qdd) else qd[:0])
        object.__setattr__(self, "q", q if len(qdd) else q[:0])

    @classmethod
    def of(cls, msg: object, dt: float) -> Plan:
        """The plan a `messages.MpcPlan` carries (any object with its fields)."""
        q0 = np.array(msg.q0, dtype=float)  # type: ignore[attr-defined]
        qdd = np.array(msg.qdd, dtype=float).reshape(-1, len(q0))  # type: ignore[attr-defined]
        return cls(msg.index, msg.node_tick, tuple(msg.step_ticks), dt,  # type: ignore[attr-defined]
                   q0, np.array(msg.qd0, dtype=float), qdd,  # type: ignore[attr-defined]
                   np.array(msg.cue_ahead, dtype=float),  # type: ignore[attr-defined]
                   np.array(msg.cue_answer, dtype=float))  # type: ignore[attr-defined]  # fmt: skip

    @property
    def n_steps(self) -> int:
        """N, its number of steps (0: the empty plan)."""
        return len(self.qdd)

    @property
    def end_tick(self) -> int:
        return self.start_tick + int(self.offsets[-1])

    def covers(self, tick: int) -> bool:
        """True if the plan reaches from its start to `tick` (the tracking law also reads two
        ticks back, which the backward extension gives)."""
        return self.n_steps > 0 and self.start_tick < tick <= self.end_tick

    def state(self, ticks: np.ndarray | int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at `ticks` (any shape; each (…, 7)), extended backward before node 0 and
        forward from the last step after the end."""
        t = np.asarray(ticks) - self.start_tick
        m = np.clip(np.searchsorted(self.offsets, t, side="right") - 1, 0, self.n_steps - 1)
        tau = ((t - self.offsets[m]) * self.dt)[..., None]
        a = self.qdd[m]
        v = self.qd[m]
        return self.q[m] + v * tau + 0.5 * a * tau * tau, v + a * tau, a

    def positions(self, ticks: np.ndarray | int) -> np.ndarray:
        return self.state(ticks)[0]


class PlanSchedule:
    """Which plan the per-tick planner follows at each tick (docs/planner.md#mpc).

    Plan i is due for the ticks `(i·U, (i+1)·U]`. `points(tick)` gives the due plan's positions
    at ticks − 2, − 1 and `tick` for `Planner.follow`; if the due plan has not arrived (real time:
    late), the newest earlier one that still reaches `tick` stands in (a shifted plan); if none
    reaches, or the due plan is empty, None: the planner brakes. Headless lockstep waits for the
    due plan instead (`has_due`), so every run follows the same plans.

    Args:
        period: U, the MPC's update period in ticks.
        qdd_max: (7,) the joints' acceleration limits (the per-tick answer's bound,
            app/mpc/fresh_cue.py).
    """

    KEEP = 4

    def __init__(self, period: int, qdd_max: np.ndarray) -> None:
        self.period = period
        self.plans: dict[int, Plan] = {}
        self.late_plans = 0
        """Plans not there when their first tick was planned (real time)."""
        self.fallback_ticks = 0
        """Ticks that followed an earlier plan than the due one."""
        self.braking_ticks = 0
        """Ticks with no plan reaching them: the planner braked."""
        self._late_seen = -1
        self.answer = FreshCueAnswer(qdd_max)
        """The per-tick answer to a fresh cue (app/mpc/fresh_cue.py)."""

    def add(self, plan: Plan) -> bool:
        """Keep `plan` unless a plan of its index or a newer one is kept already."""
        if self.plans and plan.index <= max(self.plans):
            return False
        self.plans[plan.index] = plan
        for old in sorted(self.plans)[: -self.KEEP]:
            del self.plans[old]
        return True

    def due(self, tick: int) -> int:
        return (tick - 1) // self.period

    def has_due(self, tick: int) -> bool:
        return bool(self.plans) and max(self.plans) >= self.due(tick)

    def points(self, tick: int, cue: np.ndarray | None = None) -> np.ndarray | None:
        """(3, 7) positions of the plan to follow at ticks `tick − 2 … tick`, or None; with the
        tick's aircraft cue `cue` (6,), its per-tick answer to it added (app/mpc/fresh_cue.py)."""
        due = self.due(tick)
        plan = self.plans.get(due)
        if plan is None:
            if due > self._late_seen:
                self.late_plans += 1
                self._late_seen = due
            older = [p for i, p in self.plans.items() if i < due and p.covers(tick)]
            plan = max(older, key=lambda p: p.index) if older else None
            if plan is not None:
                self.fallback_ticks += 1
        if plan is None or not plan.covers(tick):
            self.braking_ticks += 1
            return None
        positions = plan.positions(np.arange(tick - 2, tick + 1))
        if not len(plan.cue_answer):  # no per-tick answer (`answer_fresh_cue` off): nothing to add
            return positions
        return positions + self.answer.offsets(plan, tick, cue)
