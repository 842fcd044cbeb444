"""Every correction inside the robot's limits and the controller's AXISCORR window. No I/O.

The bridge's output each controller cycle of period T is a position `q` (model units, m and
rad); the correction sent is its controller reading minus the one at RSI start (`joints.py`).
`CorrectionLimits.step` moves `q` toward a target with speed v = (q_new − q)/T bounded, axis by
axis, by

    |v − v_prev| ≤ q̈_max·T                                  acceleration (eq. 16)
    |v| ≤ q̇_max                                             speed (eq. 15)
    v ≤ −q̈_max·T + √((q̈_max·T)² + 2·q̈_max·(hi − q))          can still stop before hi
    −v ≤ −q̈_max·T + √((q̈_max·T)² + 2·q̈_max·(q − lo))         … and before lo

and `q_new` clipped into [lo, hi] last, so that no target, however wrong, moves the axes out of
the window: `lo`, `hi` are the robot's position range (app/robot.py) intersected with the
AXISCORR window (Lower/Upper, relative to the pose at RSI start, in the controller's units).
The wanted speed is the target's own, (target − previous)/T, plus a catch-up of the lag
e = previous − q (where the axes should have been by the last target) at most
−a·T + √((a·T)² + 2·a·|e|), a = `CATCH_UP_SHARE`·q̈_max: a lag is taken back without
overshooting it (a target that stopped is braked onto), and a target that jumps (a command
dropped, a wild one) is followed at the limits. Without `previous` the target of the cycle is
where the axes stand (a step to reach it in one cycle). A step whose speed differs from the
wanted one by more than rounding is counted in `limited`.

`brake` decelerates every axis at the rate −v/T_stop, T_stop = max |v_i|/q̈_max,i, all stopping
together (the direction in joint space is kept, as the plant's hold does), then holds; an axis
near lo or hi brakes harder, within its own q̈_max (the stopping bounds above).
"""

from __future__ import annotations

import numpy as np

from app.robot import Limits

CATCH_UP_SHARE = 0.5
"""Share of q̈_max within which a lag behind the target is taken back: the rest is the
target's own motion's."""
ROUNDING = 1e-9
"""rad/s or m/s: a speed change below this is not a limited correction."""


def window(limits: Limits, scale: np.ndarray, start_q: np.ndarray, lower: np.ndarray,
           upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """[lo, hi] (7,) each, m and rad: the robot's range intersected with the AXISCORR window
    `lower`…`upper` (7,), controller units, around `start_q`; `scale` the joint map's."""
    a, b = start_q + lower / scale, start_q + upper / scale  # a negative sign swaps them
    return np.maximum(limits.q_min, np.minimum(a, b)), np.minimum(limits.q_max, np.maximum(a, b))


class CorrectionLimits:
    """The bridge's output position, cycle by cycle, inside the limits (module docstring).

    Args:
        limits: The robot's limits (SI).
        dt: The controller's cycle T, s.
        lo, hi: The position window (7,) each, m and rad (`window`).
        q0: Where the axes stand, at rest (7,), m and rad.
    """

    def __init__(self, limits: Limits, dt: float, lo: np.ndarray, hi: np.ndarray,
                 q0: np.ndarray) -> None:  # fmt: skip
        self.dt = dt
        self.lo, self.hi = lo, hi
        self._vmax = limits.qd_max
        self._a = limits.qdd_max
        self._at = limits.qdd_max * dt
        self.q = np.clip(np.asarray(q0, dtype=float), lo, hi)
        self.v = np.zeros_like(self.q)
        self.limited = 0
        """Steps that could not move as wanted (a limit bound them)."""

    def _stop_speed(self, distance: np.ndarray, share: float = 1.0) -> np.ndarray:
        """The largest speed toward a point `distance` ahead (≥ 0) that can still stop there,
        braking at `share`·q̈_max."""
        a = share * self._a
        at = a * self.dt
        return -at + np.sqrt(at * at + 2.0 * a * np.maximum(distance, 0.0))

    def step(self, target: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """Move toward `target` (7,), m and rad, for one cycle; the new position (owned).

        `previous`: the target of the cycle before (default: where the axes stand), so that
        the wanted speed is the target's own, (target − previous)/T, plus a correction of the
        lag e = previous − q toward it that can still brake onto it (module docstring)."""
        q, dt = self.q, self.dt
        target = np.asarray(target, dtype=float)
        previous = q if previous is None else np.asarray(previous, dtype=float)
        lag = previous - q
        catch_up = np.minimum(np.abs(lag) / dt, self._stop_speed(np.abs(lag), CATCH_UP_SHARE))
        want = (target - previous) / dt + np.sign(lag) * catch_up
        want = np.nan_to_num(want, nan=0.0, posinf=0.0, neginf=0.0)
        v = np.clip(want, self.v - self._at, self.v + self._at)
        v = np.clip(v, -self._vmax, self._vmax)
        v = self._inside(v)
        return self._move(v, bool(np.any(np.abs(v - want) > ROUNDING)))

    def _inside(self, v: np.ndarray) -> np.ndarray:
        """`v` capped so that the axes can still stop before lo and hi."""
        q = self.q
        return np.clip(v, -self._stop_speed(q - self.lo), self._stop_speed(self.hi - q))

    def brake(self) -> np.ndarray:
        """One cycle of braking to rest (module docstring); the new position (owned)."""
        t_stop = float(np.max(np.abs(self.v) / self._a))
        if t_stop <= self.dt:
            return self._move(np.zeros_like(self.v), False)
        return self._move(self._inside(self.v * (1.0 - self.dt / t_stop)), False)

    @property
    def at_rest(self) -> bool:
        return not np.any(self.v)

    def _move(self, v: np.ndarray, limited: bool) -> np.ndarray:
        q_new = np.clip(self.q + v * self.dt, self.lo, self.hi)
        self.v = (q_new - self.q) / self.dt
        self.q = q_new
        self.limited += limited
        return q_new
