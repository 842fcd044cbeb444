"""The bridge's per-cycle decision: a controller cycle in, the answer out. No I/O.

`BridgeCore.cycle` is called with every valid `<Rob>` and returns the correction to send
(E1 mm, A1–A6 deg, absolute from the pose at RSI start) and the stop flag:

1. the first cycle takes the pose at RSI start, `start`. With `approach = "refuse"` the run
   fails (`failure`) unless every axis is within the tolerance of the run's start pose; with
   `"move"` the bridge plans, once, a joint move from `start` to the start pose inside
   `approach_share` of every speed and acceleration limit (the correction limits' own profile,
   `limits.py`, each axis braking onto the target) and checks the motor torque of every cycle
   of it (`Robot.motor_torque`, eq. 10) before the first step: `phase = APPROACH`, then `READY`
   at the start pose until the first command;
2. `FOLLOWING`: the newest command (`command`, from the shell's other thread) is the target; a
   cycle without a new one is a late command, counted (`repeated`): the last command is
   repeated as the target, and the axes brake onto it within the limits (a correction repeated
   as such would stop an axis moving at speed in one cycle);
3. `stop` (the run's end, a safe or emergency stop): `STOPPING` brakes to rest within the
   limits, then `STOPPED` sets the stop flag;
4. a cycle whose IPOC does not follow the last one's (an earlier one, or one more than
   `timeout_s` later: no session of the bridge's survives such a gap) is RSI restarted under the
   bridge: the new pose at RSI start makes every later
   correction mean another pose, so the bridge answers zero (stand where the axes are), sets the
   stop flag and fails the run (`failure`).

Every correction goes through `CorrectionLimits`: inside the robot's limits and the AXISCORR
window, whatever the commands. The measured axes (`measured`) are the model's `q`.
"""

from __future__ import annotations

import collections
import dataclasses
from enum import StrEnum

import numpy as np

from app.plant.rsi.config import RsiConfig
from app.plant.rsi.joints import AXES, JointMap
from app.plant.rsi.limits import CorrectionLimits, window
from app.plant.rsi.protocol import Rob
from app.robot import Robot


class Phase(StrEnum):
    WAITING = "waiting"
    """No cycle yet."""
    APPROACH = "approach"
    READY = "ready"
    FOLLOWING = "following"
    STOPPING = "stopping"
    STOPPED = "stopped"
    FAILED = "failed"


class BridgeCore:
    """The per-cycle decision of the RSI bridge (module docstring).

    Args:
        robot: The robot model (limits, torque).
        config: `[plant.rsi]`.
        dt: The controller's cycle T, s.
        q_start: The run's start pose (7,), m and rad.
    """

    def __init__(self, robot: Robot, config: RsiConfig, dt: float, q_start: np.ndarray) -> None:
        self.robot = robot
        self.config = config
        self.dt = dt
        self.q_start = np.asarray(q_start, dtype=float)
        self.joints = JointMap(config.sign, config.offset)
        self._lower = np.asarray(config.axiscorr_lower)
        self._upper = np.asarray(config.axiscorr_upper)
        self._restart_gap_ms = 1000.0 * config.timeout_s
        self.phase = Phase.WAITING
        self.failure = ""
        """Why the run failed, one line (phase FAILED)."""
        self.start: np.ndarray | None = None
        """Controller axes at RSI start (7,), mm and deg."""
        self.measured = self.q_start.copy()
        """The newest measured position (7,), m and rad."""
        self.ipoc = -1
        self.cycles = 0
        self.repeated = 0
        """Cycles in FOLLOWING without a new command."""
        self.restarts = 0
        self.delay = 0
        """The controller's own count of late answers (`<Delay D>` of the newest cycle)."""
        self._limits: CorrectionLimits | None = None
        self._approach: collections.deque[np.ndarray] = collections.deque()
        self._command: tuple[int, np.ndarray] | None = None
        self._seen = 0
        self._stop = False
        self._zero = np.zeros(7)

    @property
    def limited(self) -> int:
        """Corrections a limit bound (`CorrectionLimits.limited`)."""
        return self._limits.limited if self._limits is not None else 0

    def command(self, seq: int, q: np.ndarray) -> None:
        """The newest command `q` (7,), m and rad; `seq` counts up with each (any thread)."""
        self._command = (seq, np.asarray(q, dtype=float))

    def stop(self) -> None:
        """Brake to rest, then set the stop flag (the run's end, a safe stop)."""
        self._stop = True

    def cycle(self, rob: Rob) -> tuple[np.ndarray, bool]:
        """The answer to `rob`: correction (7,), E1 mm then A1–A6 deg, and the stop flag."""
        self.cycles += 1
        restarted = self.ipoc >= 0 and not self.ipoc < rob.ipoc <= self.ipoc + self._restart_gap_ms
        self.ipoc, self.delay = rob.ipoc, rob.delay
        if restarted:
            self.restarts += 1
            self.start = rob.axes.copy()
            self._fail(f"the controller restarted RSI (IPOC {rob.ipoc}) during the run")
        self.measured = self.joints.to_model(rob.axes)
        if self.start is None:
            self.start = rob.axes.copy()
            self._begin()
        if self.phase is Phase.FAILED or self._limits is None:
            return self._zero, True
        limits = self._limits
        if self._stop and self.phase is not Phase.STOPPED:
            self.phase = Phase.STOPPING
        phase = self.phase
        if phase is Phase.APPROACH:
            q = limits.step(self._approach.popleft())
            if not self._approach:
                self.phase = Phase.READY
        elif phase is Phase.STOPPING:
            q = limits.brake()
            if limits.at_rest:
                self.phase = Phase.STOPPED
        elif phase is Phase.STOPPED:
            q = limits.q
        else:
            command = self._command
            fresh = command is not None and command[0] != self._seen
            if fresh:
                self._seen = command[0]
                self.phase = Phase.FOLLOWING
            elif phase is Phase.FOLLOWING:
                self.repeated += 1
            target = self.q_start if command is None else command[1]
            q = limits.step(target, settle=not fresh)
        return self.joints.to_kuka(q) - self.start, self.phase is Phase.STOPPED

    def _fail(self, why: str) -> None:
        self.phase = Phase.FAILED
        self.failure = self.failure or why

    def _begin(self) -> None:
        """The first cycle: check where the robot stands, plan the approach."""
        limits = self.robot.limits
        q0 = self.measured
        if not np.all((limits.q_min <= q0) & (q0 <= limits.q_max)):
            self._fail(f"the robot stands outside its limits at RSI start: {_axes(self.start)}")
            return
        lo, hi = window(limits, self.joints.scale, q0, self._lower, self._upper)
        if not np.all((lo <= self.q_start) & (self.q_start <= hi)):
            self._fail("the run's start pose is outside the AXISCORR window around the pose "
                       f"at RSI start {_axes(self.start)}")  # fmt: skip
            return
        diff = self.start - self.joints.to_kuka(self.q_start)
        if self.config.approach == "refuse":
            tolerance = np.array([self.config.approach_tolerance_mm]
                                 + [self.config.approach_tolerance_deg] * 6)  # fmt: skip
            off = np.abs(diff) > tolerance
            if np.any(off):
                far = ", ".join(f"{a} {d:+.3f}" for a, d, o in zip(AXES, diff, off, strict=True)
                                if o)  # fmt: skip
                allowed = f"{tolerance[1]} deg / {tolerance[0]} mm"
                self._fail(
                    f"approach = 'refuse': the robot stands off the start pose (robot − start: "
                    f"{far}; allowed {allowed})"
                )
                return
        else:
            self._approach = self._plan_approach(q0, lo, hi)
            if self.phase is Phase.FAILED:
                return
        self._limits = CorrectionLimits(limits, self.dt, lo, hi, q0)
        self.phase = Phase.APPROACH if self._approach else Phase.READY

    def _plan_approach(
        self, q0: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> collections.deque[np.ndarray]:
        limits, share = self.robot.limits, self.config.approach_share
        slow = dataclasses.replace(limits, qd_max=share * limits.qd_max,
                                   qdd_max=share * limits.qdd_max)  # fmt: skip
        mover = CorrectionLimits(slow, self.dt, lo, hi, q0)
        data = self.robot.new_pin_data()
        path, v, cycles = [], np.zeros(7), 0
        while cycles == 0 or not (mover.at_rest and np.allclose(mover.q, self.q_start, atol=1e-9)):
            cycles += 1
            q = mover.step(self.q_start, settle=True).copy()
            a = (mover.v - v) / self.dt
            v = mover.v.copy()
            tau = self.robot.motor_torque(data, q, v, a)
            if np.any(np.abs(tau) > limits.tau_max) or cycles > 10**6:
                self._fail(f"the approach move needs more than a drive's torque at {q.tolist()}")
                return collections.deque()
            path.append(q)
        return collections.deque(path)


def _axes(k: np.ndarray | None) -> str:
    return "?" if k is None else ", ".join(f"{a} {v:.3f}" for a, v in zip(AXES, k, strict=True))
