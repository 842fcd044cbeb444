"""The plant's own command guard: a command outside the robot's limits is refused, never followed.

A command `(q, q̇, q̈)` is accepted only if every entry is finite and

    q_min − ε·(q_max − q_min) ≤ q ≤ q_max + ε·(q_max − q_min)      hardware stops
    |q̇| ≤ (1 + ε)·q̇_max                                            speed (eq. 15)
    |q̈| ≤ (1 + ε)·q̈_max                                            acceleration (eq. 16)
    |(q − ΔT·q̇/2) − q_track| ≤ (1 + ε)·q̇_max·ΔT                     step per tick (eqs. 17–18)
    |a(0)|, |a(ΔT)| ≤ (1 + ε)·q̈_max                                  re-join (eq. 16)

with ε = `PlantConfig.guard_tolerance` and `(q_track, qd_track)` the joint controllers' tracking
reference (`reference.py`) at the start of the tick. Within a tick the reference moves from
q_track to q − ΔT·q̇/2 (the command delayed by half a tick, eq. 11); the step row refuses
reference steps a joint could not make at its speed limit within one sample time ΔT. For
consistent commands the step is ΔT·(q̇_{k−1} + q̇_k)/2, inside the bound whenever the speeds are.

The re-join rows bound the acceleration at both ends of the tick's cubic from the reference state
(q_track, qd_track) to (q − ΔT·q̇/2, q̇), with Δ = q − ΔT·q̇/2 − q_track:

    a(0) = (6Δ − ΔT·(4·qd_track + 2·q̇)) / ΔT²,    a(ΔT) = (−6Δ + ΔT·(2·qd_track + 4·q̇)) / ΔT²

For a consistent command stream both equal q̈ of the command (so they hold whenever it does);
they refuse a command that the reference could only re-join with a jerk beyond the drives, as
after the plant has held (braked) while the planner's trajectory went on.
"""

from __future__ import annotations

import numpy as np

from app.robot import Limits


class CommandGuard:
    """Checks commands against the robot's limits; counts the refused ones.

    Args:
        limits: The robot's limits (arrays of shape (7,), SI units).
        dt: Sample time ΔT between commands, s.
        tolerance: Relative slack ε on every limit, dimensionless.
    """

    def __init__(self, limits: Limits, dt: float, tolerance: float) -> None:
        slack = tolerance * (limits.q_max - limits.q_min)
        qd_max = (1.0 + tolerance) * limits.qd_max
        qdd_max = (1.0 + tolerance) * limits.qdd_max
        step_max = qd_max * dt
        inf = np.full_like(qd_max, np.inf)
        # rows: q, q̈, Δ = (q − ΔT·q̇/2) − q_track, q̇, qd_track, a(0), a(ΔT); the last three only
        # with qd_track, whose own row is unbounded (it only feeds the re-join rows)
        self._upper = np.stack([limits.q_max + slack, qdd_max, step_max, qd_max, inf, qdd_max,
                                qdd_max])  # fmt: skip
        self._lower = np.stack([limits.q_min - slack, -qdd_max, -step_max, -qd_max, -inf,
                                -qdd_max, -qdd_max])  # fmt: skip
        # [a(0), a(ΔT)] = rejoin @ [Δ, q̇, qd_track] (module docstring)
        self._rejoin = np.array([[6.0, -2.0 * dt, -4.0 * dt], [-6.0, 4.0 * dt, 2.0 * dt]]) / dt**2
        self._rows = np.zeros_like(self._upper)
        self._half_dt = 0.5 * dt
        self._inside = np.zeros(self._upper.shape, dtype=bool)
        self.refused = 0

    def accept(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        q_track: np.ndarray,
        qd_track: np.ndarray | None = None,
    ) -> bool:
        """True if the command `(q, q̇, q̈)` (each shape (7,)) may be followed from the reference
        state `(q_track, qd_track)`; without `qd_track` the re-join rows are not checked.

        A refused command increments `refused`. NaN fails every comparison, ±inf every bound.
        """
        rows, inside = self._rows, self._inside
        ok = q.shape == qd.shape == qdd.shape == q_track.shape
        if ok:
            rows[0] = q
            rows[1] = qdd
            np.multiply(qd, -self._half_dt, out=rows[2])
            rows[2] += q
            rows[2] -= q_track
            rows[3] = qd
            n = 4
            if qd_track is not None:
                rows[4] = qd_track
                np.matmul(self._rejoin, rows[2:5], out=rows[5:7])
                n = 7
            ok = bool(np.less_equal(self._lower[:n], rows[:n], out=inside[:n]).all()) and bool(
                np.less_equal(rows[:n], self._upper[:n], out=inside[:n]).all()
            )
        if not ok:
            self.refused += 1
        return ok
