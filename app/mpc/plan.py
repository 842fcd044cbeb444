"""A plan of the MPC: a joint trajectory, piecewise quadratic, on the tick grid.

Node m (m = 0 … N) lies at tick `start_tick + m · step_ticks`; over step m the acceleration
`qdd[m]` is constant, so at `τ` seconds into the step

    q(τ) = q[m] + qd[m] τ + qdd[m] τ²/2,     q̇(τ) = qd[m] + qdd[m] τ.

Before node 0 the first step's polynomial is extended backward (the per-tick planner's tracking
law reads the plan two ticks back, app/planner/criteria/joint_tracking.py); after node N the
plan has ended. An empty plan (no nodes) tells the planner to brake.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plan:
    index: int
    """i: used for ticks (i·P, (i+1)·P] of the update period P (docs/planner.md#mpc)."""
    start_tick: int
    """Tick of node 0."""
    step_ticks: int
    """Ticks per step."""
    dt: float
    """Base period ΔT, s."""
    q: np.ndarray
    """(N+1, 7) node positions, m | rad."""
    qd: np.ndarray
    """(N+1, 7) node speeds."""
    qdd: np.ndarray
    """(N, 7) step accelerations."""

    @property
    def steps(self) -> int:
        return len(self.qdd)

    @property
    def end_tick(self) -> int:
        return self.start_tick + self.steps * self.step_ticks

    def covers(self, tick: int) -> bool:
        """True if the plan reaches from its start to `tick` (the tracking law also reads two
        ticks back, which the backward extension gives)."""
        return self.steps > 0 and self.start_tick < tick <= self.end_tick

    def state(self, ticks: np.ndarray | int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at `ticks` (any shape; each (…, 7)), extended backward before node 0 and
        forward from the last step after the end."""
        t = np.asarray(ticks) - self.start_tick
        m = np.clip(np.floor_divide(t, self.step_ticks).astype(np.int64), 0, self.steps - 1)
        tau = ((t - m * self.step_ticks) * self.dt)[..., None]
        a = self.qdd[m]
        v = self.qd[m]
        return self.q[m] + v * tau + 0.5 * a * tau * tau, v + a * tau, a

    def positions(self, ticks: np.ndarray | int) -> np.ndarray:
        return self.state(ticks)[0]
