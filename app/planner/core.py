"""The planner core (paper sections II–IV): one QP per tick turns the head reference into `Δq`.

Per tick, from its own commanded state `q^{i−1}, Δq^{i−1}` (never the plant's; eq. 4):

1. Pinocchio terms at `(q^{i−1}, q̇^{i−1})`: head pose, head Jacobian, `M`, `τ_aux` (eq. 14).
2. Box bounds on `Δq`: speed (17–18), acceleration (19–20), position, hardware stops (22–26);
   general rows: torque (12–13).
3. Criteria rows (eq. 35): head tracking PID (31), axis-1 damping (32), posture (33–34), and
   Tikhonov regularisation.
4. PIQP solves eq. 27; `q^i = q^{i−1} + Δq^i`, `q̇^i = Δq^i/ΔT`, `q̈^i = (Δq^i − Δq^{i−1})/ΔT²`.

Status, from the planner's state: `safe_stop` from `safe_stop_step` until `restart`; `braking`
when the QP failed and the fallback was used, or when the solved step sits on a bound that
the hardware-stop limit set (eqs. 22–26: that joint brakes toward its stop); `tracking` else.

The *braking step*: every joint decelerating at its `q̈_brake = brake_share · q̈_max` toward
rest without reversing, `Δq_j = sign(Δq_j^{i−1}) max(|Δq_j^{i−1}| − q̈_brake ΔT², 0)`. It lies
inside every box bound: acceleration since `q̈_brake ≤ q̈_max`, speed since it slows, the
hardware stops since it is the braking the stop condition plans with (its invariant
`q + s(Δq) ≤ q_max` holds at every tick, see `constraints/hardware_stop.py`), and position by
that invariant. So the box is never empty.

Fallback (any QP status but SOLVED, counted in `infeasible_steps`): the step of least torque
excess inside the box, nearest the braking step among those of equal excess (`fallback.py`):
inside the position, speed, acceleration and hardware-stop limits, and past the torque bound
only by what every step inside them would be. If PIQP fails on that too, the braking step.

Safe stop (`safe_stop_step`): a second QP brakes toward the braking step, `min |Δq − Δq_brake|²`
under all limits plus `0 ≤ Δq_j/Δq_j^{i−1} ≤ 1` (no joint speeds up or reverses); if it fails,
the fallback above among the steps that also slow every moving joint by at least `STOP_FLOOR`
(a tenth) of `q̈_brake`, so that the stop ends within ten times its braking time whatever the
torque (the braking step is among them). At rest it holds `Δq = 0`.

The expected torque reported is `M^{i−1} q̈^i + τ_aux^{i−1}`, the exact inverse dynamics (motor
torque, counterbalance removed) of the commanded acceleration at the state it starts from.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from app.errors import ConfigError
from app.messages import PlannerStatus
from app.planner.config import PlannerConfig
from app.planner.constraints import (
    AccelerationLimit,
    HardwareStopLimit,
    PositionLimit,
    SpeedLimit,
    TorqueLimit,
)
from app.planner.criteria import (
    HeadTracking,
    JointTracking,
    NullspaceDamping,
    PostureTask,
    Regularization,
)
from app.planner.fallback import LeastTorqueExcess
from app.planner.model_terms import ModelTerms
from app.planner.solve import QpSolver, stack_criteria
from app.planner.state import TickState

if TYPE_CHECKING:
    from app.robot import Limits, Robot


STOP_FLOOR = 0.1
"""The least deceleration of a safe stop whose braking QP failed, as a share of `q̈_brake`."""


@dataclass
class PlannerOutput:
    """One commanded trajectory point (SI: m | rad, /s, /s², N | N·m)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    """Expected motor torque of the commanded acceleration, (7,)."""
    status: PlannerStatus
    """tracking | braking | safe_stop (module docstring)."""
    active_constraints: list[str] = field(default_factory=list)
    """Rows at their bound, e.g. ["torque[2]", "speed[0]", "stop[3]"]."""
    solve_time_us: float = 0.0
    """Wall time of the whole tick, µs."""


class Planner:
    """Optimization-based planner of one robot. Starts at rest at `q0` (default `q_home`).

    Args:
        robot: the loaded robot model (`app.robot.load_robot()`).
        config: gains, weights and solver settings.
        dt: sample time ΔT, s.
        q0: start position, (7,), m | rad, inside the joint range.
    """

    def __init__(
        self, robot: Robot, config: PlannerConfig, dt: float, q0: np.ndarray | None = None
    ) -> None:
        limits = planning_limits(robot.limits, config)
        n = robot.pin_model.nv
        if not (np.isfinite(dt) and 0.0 < dt <= 0.1):
            raise ConfigError(f"dt = {dt}: expected 0 < dt ≤ 0.1 s")
        for name in ("qd_max", "qdd_max", "tau_max"):
            value = getattr(limits, name)
            if value.shape != (n,) or not np.all(np.isfinite(value)) or np.any(value <= 0.0):
                raise ConfigError(f"robot limit {name} = {value}: expected {n} positive values")
        if np.any(limits.q_min >= limits.q_max):
            raise ConfigError(f"joint range q_min {limits.q_min} ≥ q_max {limits.q_max}")
        q_posture = posture(robot, config)
        q0 = robot.q_home if q0 is None else np.asarray(q0, dtype=float)
        if np.any(q0 < limits.q_min) or np.any(q0 > limits.q_max):
            raise ConfigError(
                f"q0 = {q0}: outside the joint range [{limits.q_min}, {limits.q_max}]"
            )
        self.robot, self.config, self.dt, self.n = robot, config, float(dt), n
        self.limits = limits
        self.q0 = q0.copy()
        self.qdd_brake = config.brake_share * limits.qdd_max
        self.terms = ModelTerms(robot)
        self.state = TickState(dt=self.dt, q=q0.copy(), dq=np.zeros(n), terms=self.terms)

        self.stop = HardwareStopLimit(
            limits.q_min, limits.q_max, limits.qd_max, limits.qdd_max, self.qdd_brake
        )
        self.box_limits = [
            SpeedLimit(limits.qd_max),
            AccelerationLimit(limits.qdd_max),
            PositionLimit(limits.q_min, limits.q_max),
            self.stop,
        ]
        self._stop_index = self.box_limits.index(self.stop)
        self.torque = TorqueLimit(limits.tau_max, config.torque_margin)
        self.tracking = HeadTracking(config)
        self.joint_tracking = JointTracking(
            limits.qd_max, config.mpc.tracking_bandwidth_rad_s, self.dt
        )
        if config.kind == "mpc":  # the plan sets the whole joint motion, null space included
            self.criteria = [self.joint_tracking, Regularization(config.regularization, n)]
        else:
            self.criteria = [
                self.tracking,
                NullspaceDamping(config.k2),
                PostureTask(q_posture, config.k3),
                Regularization(config.regularization, n),
            ]
        m = sum(c.size for c in self.criteria)
        self.A, self.b = np.zeros((m, n)), np.zeros(m)
        self.G = np.zeros((self.torque.size, n))
        self.h_l, self.h_u = np.zeros(self.torque.size), np.zeros(self.torque.size)
        self._lowers = np.zeros((len(self.box_limits), n))
        self._uppers = np.zeros((len(self.box_limits), n))
        self.lower, self.upper = np.zeros(n), np.zeros(n)
        scale = limits.qd_max * self.dt
        solver_args = (scale, self.torque.size, config.max_iter, config.eps_abs, config.active_tol)
        self.qp = QpSolver(*solver_args)
        self.brake_qp = QpSolver(*solver_args)
        self.fallback = LeastTorqueExcess(scale, limits.qdd_max, self.dt, config.max_iter,
                                          config.eps_abs, config.active_tol)  # fmt: skip
        self._eye = np.eye(n)
        self._brake_target = np.zeros(n)
        self.infeasible_steps = 0
        """Ticks whose QP did not return SOLVED (the fallback was commanded)."""
        self.safe_stop_steps = 0
        """Ticks spent in safe_stop."""
        self.in_safe_stop = False
        self.rejoins = 0
        """Times the planner went on from where the plant held (`rejoin`)."""
        self.timing_us = np.zeros(3)
        """Last `step`: Pinocchio terms, QP assembly (bounds, rows, criteria), solve, µs."""
        self.restart()

    # ----------------------------------------------------------------------------- public

    def start_at(self, q0: np.ndarray) -> None:
        """Start the run at rest at q0 (7,), m | rad, inside the joint range (app/planner/start.py
        finds the q0 of a head pose); clears the PID integral."""
        q0 = np.asarray(q0, dtype=float)
        if np.any(q0 < self.limits.q_min) or np.any(q0 > self.limits.q_max):
            raise ConfigError(
                f"q0 = {q0}: outside the joint range [{self.limits.q_min}, {self.limits.q_max}]"
            )
        self.q0 = q0.copy()
        self.state.q[:] = q0
        self.state.dq[:] = 0.0
        self.restart()

    def restart(self) -> None:
        """Leave safe_stop and resume tracking from the current commanded state (at rest if the
        safe stop has finished). Clears the PID integral."""
        self.in_safe_stop = False
        self.tracking.reset()

    def rejoin(self, q: np.ndarray) -> None:
        """Go on from rest at `q` (7,), where the plant came to rest in a hold: the commanded
        state becomes `(q, Δq = 0)` and the PID integral is cleared. The plant brakes harder than
        the planner plans to (hold_deceleration ≥ brake_share), so `q` lies inside the range the
        hardware-stop limit kept the commanded state in."""
        self.state.q[:] = q
        self.state.dq[:] = 0.0
        self.tracking.reset()
        self.rejoins += 1

    def step(
        self, p_WH: np.ndarray, q_WH: np.ndarray, v_WH: np.ndarray, omega_WH: np.ndarray
    ) -> PlannerOutput:
        """One tick toward the head reference (the washout's): position `p_WH` (m), orientation
        `q_WH` ([w, x, y, z], H into W), velocity `v_WH` (m/s) and angular velocity `omega_WH`
        (rad/s), all in W. In safe_stop this is `safe_stop_step`."""
        if self.in_safe_stop:
            return self.safe_stop_step()
        t0 = time.perf_counter()
        self._prepare()
        self.tracking.set_reference(p_WH, q_WH, v_WH, omega_WH)
        return self._track(t0)

    def follow(self, q_before: np.ndarray, q_last: np.ndarray, q_next: np.ndarray) -> PlannerOutput:
        """One tick along a joint-space plan (`kind = "mpc"`): the plan's positions at ticks
        i − 2, i − 1 and i (m | rad), tracked by `JointTracking` inside every limit. In
        safe_stop this is `safe_stop_step`."""
        if self.in_safe_stop:
            return self.safe_stop_step()
        t0 = time.perf_counter()
        self._prepare()
        self.joint_tracking.set_reference(q_before, q_last, q_next)
        return self._track(t0)

    def brake(self) -> PlannerOutput:
        """One tick braking toward rest within every limit, as `safe_stop_step` does, but
        without entering safe_stop (status braking): the tick of a plan that has not come."""
        if self.in_safe_stop:
            return self.safe_stop_step()
        t0 = time.perf_counter()
        self._prepare()
        target, active = self._braking_toward_rest()
        return self._commit(target, PlannerStatus.BRAKING, active, t0)

    def _track(self, t0: float) -> PlannerOutput:
        """Solve the tick's criteria under the limits (after `_prepare` and the reference)."""
        stack_criteria(self.criteria, self.state, self.A, self.b)
        t_assembled = time.perf_counter()
        solved = self.qp.solve(self.A, self.b, self.G, self.h_l, self.h_u, self.lower, self.upper)
        self.timing_us[1] = (t_assembled - t0) * 1e6 - self.timing_us[0]
        self.timing_us[2] = self.qp.solve_time_us
        if solved:
            step, (active, stopping) = self.qp.step, self._active_rows(self.qp)
            status = PlannerStatus.BRAKING if stopping else PlannerStatus.TRACKING
        else:
            self.infeasible_steps += 1
            step, active, status = self._fallback_step(), [], PlannerStatus.BRAKING
        self.tracking.integrate = solved and not active  # anti-windup
        return self._commit(step, status, active, t0)

    def safe_stop_step(self) -> PlannerOutput:
        """One tick of braking every joint to standstill within its limits; holds at rest."""
        t0 = time.perf_counter()
        self.in_safe_stop = True
        self.safe_stop_steps += 1
        self._prepare()
        target, active = self._braking_toward_rest()
        return self._commit(target, PlannerStatus.SAFE_STOP, active, t0)

    # ---------------------------------------------------------------------------- private

    def _braking_toward_rest(self) -> tuple[np.ndarray, list[str]]:
        """The step of the braking QP (module docstring, safe stop) and its active rows; the
        braking step itself if that QP fails (counted in `infeasible_steps`). After
        `_prepare`."""
        target = self._braking_step()
        active: list[str] = []
        if np.any(self.state.dq != 0.0):
            d = self.state.dq
            np.maximum(self.lower, np.minimum(d, 0.0), out=self.lower)  # no speeding up,
            np.minimum(self.upper, np.maximum(d, 0.0), out=self.upper)  # no reversal
            if np.all(self.lower <= self.upper):
                self._brake_target[:] = target
                solved = self.brake_qp.solve(
                    self._eye,
                    self._brake_target,
                    self.G,
                    self.h_l,
                    self.h_u,
                    self.lower,
                    self.upper,
                )
                if solved:
                    target, active = self.brake_qp.step, self._active_rows(self.brake_qp)[0]
                    # a residual speed within the solver tolerance is rest, where rest is allowed
                    rest = (np.abs(target) <= self.config.active_tol * self.qp.scale) & (
                        (self.lower <= 0.0) & (self.upper >= 0.0)
                    )
                    target[rest] = 0.0
                else:
                    self.infeasible_steps += 1
                    target = self._slowing_fallback(target)
        return target, active

    def _slowing_fallback(self, braking: np.ndarray) -> np.ndarray:
        """The safe stop's step when its QP failed: the least torque excess (`fallback.py`) among
        the steps that slow every moving joint by at least `STOP_FLOOR` of its braking, inside the
        box and with no joint reversing (the bounds `_braking_toward_rest` set); else `braking`,
        the braking step, which is among them."""
        d = self.state.dq
        floor = np.maximum(np.abs(d) - STOP_FLOOR * self.qdd_brake * self.dt**2, 0.0)
        lower = np.maximum(self.lower, np.minimum(np.copysign(floor, d), 0.0))
        upper = np.minimum(self.upper, np.maximum(np.copysign(floor, d), 0.0))
        return self._least_excess(lower, upper, braking)

    def _prepare(self) -> None:
        """Model terms at the commanded state, box bounds and torque rows."""
        state = self.state
        t0 = time.perf_counter()
        self.terms.update(state.q, state.dq / self.dt)
        self.timing_us[0] = (time.perf_counter() - t0) * 1e6
        for k, limit in enumerate(self.box_limits):
            limit.compute_bounds(state, self._lowers[k], self._uppers[k])
        np.maximum.reduce(self._lowers, axis=0, out=self.lower)
        np.minimum.reduce(self._uppers, axis=0, out=self.upper)
        self.torque.compute_rows(state, self.G, self.h_l, self.h_u)

    def _fallback_step(self) -> np.ndarray:
        """The step of least torque excess inside the box, else the braking step (module
        docstring). After `_prepare`."""
        return self._least_excess(self.lower, self.upper, self._braking_step())

    def _least_excess(self, lower: np.ndarray, upper: np.ndarray, braking: np.ndarray
                      ) -> np.ndarray:  # fmt: skip
        """The step of least torque excess in `lower ≤ Δq ≤ upper` (`fallback.py`), nearest
        `braking`, the braking step, which lies in those bounds; that step if PIQP fails."""
        step = self.fallback.step(self.G, self.h_l, self.h_u, lower, upper, braking)
        return braking if step is None else step

    def _braking_step(self) -> np.ndarray:
        """Every joint decelerating at q̈_brake toward rest, no reversal (module docstring)."""
        d = self.state.dq
        slowed = np.maximum(np.abs(d) - self.qdd_brake * self.dt**2, 0.0)
        return np.copysign(slowed, d)

    def _active_rows(self, qp: QpSolver) -> tuple[list[str], bool]:
        """Names of the rows at their bound after the last solve (a box bound is named after the
        limit that set it this tick, e.g. "speed[0]", "stop[3]", "torque[2]"), and whether one
        of them is a bound the hardware-stop limit set (that joint brakes toward its stop)."""
        if not qp.any_active:
            return [], False
        lower_src = np.argmax(self._lowers, axis=0)  # the limit that set each joint's bound
        upper_src = np.argmin(self._uppers, axis=0)
        names, stopping, stop = [], False, self._stop_index
        for active, source in ((qp.active_lower, lower_src), (qp.active_upper, upper_src)):
            for j in np.flatnonzero(active).tolist():
                k = int(source[j])
                names.append(f"{self.box_limits[k].name}[{j}]")
                stopping |= k == stop
        names.extend(f"{self.torque.name}[{j}]" for j in np.flatnonzero(qp.active_rows).tolist())
        return names, stopping

    def _commit(
        self, step: np.ndarray, status: PlannerStatus, active: list[str], t0: float
    ) -> PlannerOutput:
        """Integrate the step (eqs. 4, 11) and report it."""
        state, dt = self.state, self.dt
        tau = self.torque.predicted_torque(state, step)
        qdd = (step - state.dq) / dt**2
        q = np.add(state.q, step)
        np.maximum(q, self.limits.q_min, out=q)  # clip into the range
        np.minimum(q, self.limits.q_max, out=q)
        state.q[:] = q
        state.dq[:] = step
        return PlannerOutput(
            q=q,
            qd=step / dt,
            qdd=qdd,
            tau=tau,
            status=status,
            active_constraints=active,
            solve_time_us=(time.perf_counter() - t0) * 1e6,
        )


def posture(robot: Robot, config: PlannerConfig) -> np.ndarray:
    """The preferred posture of eq. 33 (`planner.q_posture`, else the robot's home pose), (7,);
    ConfigError naming each joint outside the range the planner plans in (the joint range less
    `position_margin`), checked when a scenario is loaded."""
    if config.q_posture is None:
        return robot.q_home.copy()
    q = np.asarray(config.q_posture, dtype=float)
    limits = planning_limits(robot.limits, config)
    outside = [
        f"{name} = {value:g} not in {lo:g} … {hi:g}"
        for name, value, lo, hi in zip(
            robot.joint_names, q, limits.q_min, limits.q_max, strict=True
        )
        if not lo <= value <= hi
    ]
    if outside:
        raise ConfigError(
            f"planner.q_posture = {config.q_posture}: {'; '.join(outside)} (each joint's range "
            f"less planner.position_margin = {config.position_margin:g}; m, then rad)"
        )
    return q


def planning_limits(limits: Limits, config: PlannerConfig) -> Limits:
    """The robot's limits less the planner's reserve for the plant's tracking error."""
    keep = 1.0 - config.tracking_margin
    return dataclasses.replace(
        limits,
        q_min=limits.q_min + config.position_margin,
        q_max=limits.q_max - config.position_margin,
        qd_max=keep * limits.qd_max,
        qdd_max=keep * limits.qdd_max,
    )
