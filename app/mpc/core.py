"""The MPC core: every update period, one plan of the joint motion over the horizon. No I/O.

Timing (docs/planner.md#mpc), with U = `update_ticks`: plan i starts at tick `s_i = i·U` and is
what the per-tick planner follows over the ticks `(i·U, (i+1)·U]`. Plans 0 and 1 are made
before the run, from rest; plan i ≥ 2 is made when the planner's command of tick `(i−1)·U`
has been observed, so the solve has one update period before its plan is due.

One update (`update`), for plan i:

0. The preview's prediction of the aircraft cue from the observed tick on (a live preview,
   app/mpc/preview.py: the aircraft flown ahead, or the cue's trend), timed with the update.
1. Prediction: the planner follows plan i−1 over the ticks before `s_i`; its tracking error at
   the update tick (command − plan) decays by the tracking law's own recursion
   (app/planner/criteria/joint_tracking.py), which gives the joint state at `s_i`. The
   perception state ξ, propagated tick by tick from the observed commands (`observe`), is carried
   on along plan i−1's predicted cue to `s_i`.
2. Linearisation about plan i−1 shifted to the new nodes (after its end: at rest at its last
   node): per step, the head cue and its Jacobians at the step's midpoint (app/mpc/head_cue.py),
   mapped onto the step's start node and acceleration; the motor torque and its Jacobians
   (Pinocchio's RNEA derivatives) there likewise, for the torque rows.
3. The aircraft cue per step (the preview's mean over the step's ticks) and the QP
   (app/mpc/horizon_qp.py). Each channel's perceived error is weighted by its threshold over
   the RMS perceived error the previous plan predicted for it, if larger (`reweighting`): one
   step per update of iteratively reweighted least squares toward the sum over channels of
   each channel's RMS error, in thresholds. A large error that no motion can remove (a
   sustained load factor above 1 g) then weighs in proportion to itself, not to its square,
   and cannot buy a small gain of its own with false cues on the quiet channels.
4. On success, the plan; on failure (any PIQP status but SOLVED) plan i−1 again, if it reaches
   to the end of plan i's period (a shifted plan), else the empty plan (the planner brakes).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from app.mpc.head_cue import HeadCue
from app.mpc.horizon_qp import HorizonQp
from app.mpc.plan import Plan
from app.mpc.preview import Preview
from app.mpc.terms.base import Linearisation, QpLimits
from app.planner.config import PlannerConfig
from app.planner.core import planning_limits, posture
from app.planner.criteria.joint_tracking import error_after, tracking_gains

if TYPE_CHECKING:
    from app.robot import Robot


class Mpc:
    """Args:
    robot: the robot model.
    config: the planner's parameters (`config.mpc` for the MPC's own).
    dt: base period ΔT, s.
    preview: the expected aircraft cue.
    q0: start position at rest, (7,); default the robot's home pose.
    """

    def __init__(
        self,
        robot: Robot,
        config: PlannerConfig,
        dt: float,
        preview: Preview,
        q0: np.ndarray | None = None,
    ) -> None:
        mpc = config.mpc
        self.robot = robot
        limits = planning_limits(robot.limits, config)
        self.qp = HorizonQp(
            mpc,
            dt,
            QpLimits(
                limits.q_min,
                limits.q_max,
                limits.qd_max,
                limits.qdd_max,
                limits.tau_max * (1.0 - config.torque_margin),
                config.brake_share * limits.qdd_max,
            ),
            posture(robot, config),
        )
        self.dt = dt
        self.period = mpc.update_ticks
        self.step_ticks = tuple(mpc.horizon_step_ticks())
        """Ticks of each step of the horizon."""
        self.N = mpc.horizon_steps
        self.preview = preview
        self.head_cue = HeadCue(robot)
        self.gains = tracking_gains(mpc.tracking_bandwidth_rad_s, dt)
        self.perception = self.qp.perception
        self._A_tick, self._B_tick = self.perception.discrete(dt)
        self.q0 = np.array(robot.q_home if q0 is None else q0, dtype=float)
        n = len(self.q0)
        self.n = n
        rest = np.zeros(n)
        self.xi = self.perception.steady_state(self._cue_error(1, self.q0, rest, rest))
        """Perception state of the commanded motion's cue error at the last observed tick."""
        self._last_error = np.zeros(6)
        self.q_cmd, self.dq_cmd = self.q0.copy(), np.zeros(n)
        self.observed_tick = 0
        self.last: Plan | None = None
        """The newest plan made (or re-issued)."""
        self.solves = 0
        self.failures = 0
        """Solves that did not return SOLVED (the previous plan or the empty plan was issued)."""
        self.empty_plans = 0
        """Failures after which no plan reached far enough: the planner brakes."""
        self.solve_times_us: list[float] = []
        """Wall time of each update (prediction, linearisation, QP, plan), µs."""
        self.iterations: list[int] = []
        self.failure_status: list[str] = []
        self._lin = Linearisation.zeros(self.N, n)
        self.reweighting = mpc.reweighting
        self.channel_scale = np.ones(6)
        """Each channel's weight factor of the next solve (step 3 of the module docstring)."""
        ticks = np.array(self.step_ticks)
        self._h = ticks * dt
        offsets = np.concatenate([[0], np.cumsum(ticks)])
        self._mid = offsets[:-1] + 0.5 * ticks
        """Each step's middle, ticks after node 0."""
        self._nodes = offsets[1:]
        """Ticks from node 0 to nodes 1 … N."""
        self._horizon_ticks = np.arange(1, offsets[-1] + 1)
        self._step_starts = offsets[:-1]
        """Where each step's ticks begin in `_horizon_ticks` (for the cue's mean per step)."""
        self._answered = int(np.sum(offsets[:-1] < 2 * self.period))
        """Steps a plan's per-tick answer covers (`answer_fresh_cue`): those that begin within
        two update periods of its start (its own period, and the next one if that plan is
        late)."""
        self._answered_ticks = int(offsets[self._answered])
        """The ticks those steps hold (the plan's `cue_ahead`)."""

    # ----------------------------------------------------------------------------- public

    def start(self, q0: np.ndarray | None = None) -> list[Plan]:
        """Plans 0 and 1, from rest at `q0` (where the planner starts, app/chain.py `start_mpc`;
        default the constructor's), made before the run's first tick."""
        if q0 is not None:
            self.q0 = np.array(q0, dtype=float)
            self.q_cmd[:] = self.q0
            rest = np.zeros(self.n)
            self.xi = self.perception.steady_state(self._cue_error(1, self.q0, rest, rest))
        rest = self._rest(-1, 0, self.q0)
        self.last = self._solve(0, 0, self.q0, np.zeros(self.n), self.xi, rest)
        return [self.last, self.update()]  # plan 1 as if the command of tick 0 were at q0

    def observe(self, tick: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """The planner's command of `tick` (its q, q̇, q̈): carries the perception state on."""
        self.preview.hold_after(tick)
        for _ in range(self.observed_tick + 1, tick):  # missed ticks: the last error holds
            self.xi = self._A_tick @ self.xi + self._B_tick @ self._last_error
        self._last_error = self._cue_error(tick, q, qd, qdd)
        self.xi = self._A_tick @ self.xi + self._B_tick @ self._last_error
        self.q_cmd[:] = q
        self.dq_cmd[:] = np.asarray(qd, float) * self.dt
        self.observed_tick = tick

    def is_update_tick(self, tick: int) -> bool:
        """True at the ticks whose command starts an update (U, 2U, …)."""
        return tick > 0 and tick % self.period == 0

    def next_start(self) -> int:
        """The start tick of the plan `update` would make now."""
        return (self.observed_tick // self.period + 1) * self.period

    def update(self) -> Plan:
        """The next plan from the last observed command: plan i = ⌊tick/U⌋ + 1, starting at
        i·U (one update period ahead when the command's tick is an update tick, (i−1)·U; less
        when a real-time update comes late)."""
        assert self.last is not None, "start() first"
        t0 = time.perf_counter()
        self.preview.predict()  # the expected cue from the observed tick on (a live preview)
        tick = self.observed_tick
        start = self.next_start()
        index = start // self.period
        prev = self.last
        if prev.n_steps:
            q_p = prev.positions(np.array([tick - 1, tick]))
            e = self.q_cmd - q_p[1]
            d = self.dq_cmd - (q_p[1] - q_p[0])
            q_s, v_s, xi_s = self._predict(prev, tick, start, e, d, self.xi)
            about = prev
        else:  # the planner brakes over this period: plan from where it will be, about rest
            q_s, v_s, xi_s = self._predict_braking(tick, start)
            about = self._rest(prev.index, start, q_s)
        self.last = self._solve(index, start, q_s, v_s, xi_s, about, prev, t0=t0)
        return self.last

    # ---------------------------------------------------------------------------- private

    def _cue_error(self, tick: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.head_cue.value(q, qd, qdd) - self.preview.at(np.array(tick))

    def _predict(
        self, plan: Plan, tick: int, start: int, e: np.ndarray, d: np.ndarray, xi: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, mean speed over the last tick and perception state at `start`, the
        planner following `plan` from the error `(e, d)` at `tick`."""
        e, d = error_after(e, d, start - tick, self.gains)
        ticks = np.arange(tick + 1, start + 1)
        q, qd, qdd = plan.state(ticks)
        r = self.preview.at(ticks)
        xi = xi.copy()
        for k in range(len(ticks)):
            y = self.head_cue.value(q[k], qd[k], qdd[k])
            xi = self._A_tick @ xi + self._B_tick @ (y - r[k])
        q_last = plan.positions(np.array(start - 1))
        return q[-1] + e, (q[-1] - q_last + d) / self.dt, xi

    def _predict_braking(self, tick: int, start: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, mean speed over the last tick and perception state at `start`, the
        planner braking every joint at q̈_brake from the last command (`Planner.brake`,
        without its limits)."""
        q, dq = self.q_cmd.copy(), self.dq_cmd.copy()
        xi = self.xi.copy()
        loss = self.qp.limits.qdd_brake * self.dt**2
        for k in range(tick + 1, start + 1):
            dq_next = np.copysign(np.maximum(np.abs(dq) - loss, 0.0), dq)
            q += dq_next
            e = self._cue_error(k, q, dq_next / self.dt, (dq_next - dq) / self.dt**2)
            xi = self._A_tick @ xi + self._B_tick @ e
            dq = dq_next
        return q, dq / self.dt, xi

    def _rest(self, index: int, start: int, q: np.ndarray) -> Plan:
        """A plan holding `q` at rest from `start` (what the first plan and a plan after an
        empty one are linearised about)."""
        n = self.n
        return Plan(index, start, self.step_ticks, self.dt, q.copy(), np.zeros(n),
                    np.zeros((self.N, n)))  # fmt: skip

    def _solve(
        self,
        index: int,
        start: int,
        q0: np.ndarray,
        v0: np.ndarray,
        xi0: np.ndarray,
        prev: Plan,
        issued: Plan | None = None,
        t0: float | None = None,
    ) -> Plan:
        """Plan `index` from `start`, linearised about `prev`; on failure `issued` (default
        `prev`: the last plan issued) again, or the empty plan. The update's time counts from
        `t0` (default now)."""
        t0 = time.perf_counter() if t0 is None else t0
        self._linearise(prev, start)
        cue = self.preview.at(start + self._horizon_ticks)
        r = np.add.reduceat(cue, self._step_starts, axis=0) / self._h[:, None] * self.dt
        a_prev = prev.state(np.array(start))[2] if start < prev.end_tick else np.zeros(self.n)
        solution = self.qp.solve(q0, v0, xi0, a_prev, self._lin, r, self.channel_scale)
        self.solves += 1
        if solution is not None:
            if self.reweighting:  # IRLS toward Σ_c |ê_c| (module docstring, step 3)
                thr = self.perception.thresholds
                self.channel_scale = thr / np.maximum(solution.perceived_rms, thr)
            plan = Plan(index, start, self.step_ticks, self.dt, q0, solution.v[0], solution.a,
                        *self._answer(cue, solution.cue_answer))  # fmt: skip
            self.iterations.append(solution.iterations)
        else:
            self.failures += 1
            self.failure_status.append(str(self.qp.status))
            plan = self._fallback(index, start, prev if issued is None else issued)
        self.solve_times_us.append((time.perf_counter() - t0) * 1e6)
        return plan

    def _answer(self, cue: np.ndarray, answer: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """The plan's per-tick answer: the cue it expects at the ticks of its first steps, and
        those steps' ∂a/∂d (none without `answer_fresh_cue`)."""
        if answer is None:
            return np.zeros((0, 6)), np.zeros((0, self.n, 6))
        return cue[: self._answered_ticks], answer[: self._answered]

    def _fallback(self, index: int, start: int, prev: Plan) -> Plan:
        """The previous plan re-issued as plan `index` if it reaches through this plan's
        period, else the empty plan."""
        if prev.n_steps and prev.end_tick >= start + self.period:
            return Plan(index, prev.start_tick, prev.step_ticks, prev.dt, prev.q0, prev.qd0,
                        prev.qdd, prev.cue_ahead, prev.cue_answer)  # fmt: skip
        self.empty_plans += 1
        n = self.n
        return Plan(index, start, (), self.dt, self.q_cmd.copy(), np.zeros(n), np.zeros((0, n)))

    def _linearise(self, prev: Plan, start: int) -> None:
        """Fill `_lin` about `prev` at the new steps' midpoints (module docstring, step 2)."""
        mid = start + self._mid
        q, v, a = prev.state(mid)
        after = mid > prev.end_tick
        if np.any(after):
            q[after] = prev.q[-1]
            v[after] = 0.0
            a[after] = 0.0
        lin, head = self._lin, self.head_cue
        for k, h in enumerate(self._h):
            y = head.linearize(q[k], v[k], a[k])
            lin.Cq[k], lin.Cv[k], lin.Ca[k] = _onto_start(h, head.dy_dq, head.dy_dqd, head.dy_dqdd)
            lin.c[k] = y - head.dy_dq @ q[k] - head.dy_dqd @ v[k] - head.dy_dqdd @ a[k]
            lin.y[k] = y
            # the motor torque τ = M q̈ + τ_aux likewise: ∂τ/∂q̈ = M, so t = τ̄ − Tq q̄ − Tv v̄ − M ā
            Tq, Tv = head.dtau_dq, head.dtau_dqd
            lin.Tq[k], lin.Tv[k], lin.Ta[k] = _onto_start(h, Tq, Tv, head.M)
            lin.t[k] = head.tau_aux - Tq @ q[k] - Tv @ v[k]
        nodes = start + self._nodes
        q_node = prev.positions(nodes)
        q_node[nodes > prev.end_tick] = prev.q[-1]
        lin.q_node[:] = q_node
        for k, R_ref in enumerate(self.preview.attitude(nodes)):
            lin.e[k], lin.E[k] = head.attitude_error(q_node[k], R_ref)


def _onto_start(h: float, Jq: np.ndarray, Jv: np.ndarray, Ja: np.ndarray) -> tuple[np.ndarray, ...]:
    """Jacobians in (q, q̇, q̈) at a step's midpoint, mapped onto its start node (q_k, v_k) and
    acceleration a_k: q_mid = q_k + v_k h/2 + a_k h²/8, v_mid = v_k + a_k h/2 (h: the step, s)."""
    return Jq, Jq * (0.5 * h) + Jv, Jq * (h * h / 8.0) + Jv * (0.5 * h) + Ja
