"""The cue at the pilot's head as a function of the joint motion, and its linearisation.

The head IMU reads (docs/conventions.md#frames-units-signs, app/plant/imu.py)

    f_H = R_WHᵀ (a_H − g),        ω_H = R_WHᵀ ω_WH,

with `a_H` the classical acceleration of the head's origin in W, `g` the gravity vector and
`R_WH(q)` the head's orientation. In the head's own (LOCAL) axes, with `(v, ω)` the head's
spatial velocity and `(α_v, α_ω)` its spatial acceleration, both LOCAL (Pinocchio's
`getFrameVelocity`, `getFrameAcceleration`):

    f_H = α_v + ω × v − R_WHᵀ g,   ω_H = ω.                                   (1)

Its derivatives with respect to the joint position `q`, speed `q̇` and acceleration `q̈` come
from Pinocchio's kinematic derivatives (`computeForwardKinematicsDerivatives`,
`getFrameAccelerationDerivatives`, LOCAL): `∂V/∂q` of the velocity, `∂A/∂q`, `∂A/∂q̇`, and
`∂A/∂q̈ = ∂V/∂q̇ = J` (the LOCAL Jacobian). With `[x]×` the cross-product matrix,

    ∂f/∂q  = ∂α_v/∂q + [ω]× ∂v/∂q − [v]× ∂ω/∂q − [R_WHᵀ g]× J_ω,
    ∂f/∂q̇ = ∂α_v/∂q̇ + [ω]× J_v − [v]× J_ω,           ∂f/∂q̈ = J_v,
    ∂ω_H/∂q = ∂ω/∂q,   ∂ω_H/∂q̇ = J_ω,                ∂ω_H/∂q̈ = 0,

the last term of ∂f/∂q because a small turn δθ = J_ω δq of the head turns gravity in its axes
by `(I − [δθ]×) R_WHᵀ g`, so that `−R_WHᵀ g` changes by `−[R_WHᵀ g]× δθ`. Tilting the cell to
let gravity stand in for a sustained acceleration (tilt coordination) is exactly this term.
tests/test_mpc_head_cue.py checks (1) against MuJoCo's sensors and every Jacobian against finite
differences.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from app.robot import Robot


def _cross_matrix(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


class HeadCue:
    """The head cue `y = (f_H, ω_H)` (6,) of a joint motion (m/s², rad/s; H axes, FLU).

    Args:
        robot: the robot model; Pinocchio's gravity is the MJCF's (app/robot.py).
    """

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._model = robot.pin_model
        self._data = robot.new_pin_data()
        self._frame = robot.head_frame_id
        self._g = np.array(self._model.gravity.linear, dtype=float)
        n = self._model.nv
        self.dy_dq = np.zeros((6, n))
        """∂y/∂q of the last `linearize`, (6, 7)."""
        self.dy_dqd = np.zeros((6, n))
        """∂y/∂q̇, (6, 7)."""
        self.dy_dqdd = np.zeros((6, n))
        """∂y/∂q̈, (6, 7) (rows 3–5 zero)."""
        self.M = np.zeros((n, n))
        """Mass matrix at the last `linearize`'s q, (7, 7)."""
        self.tau_aux = np.zeros(n)
        """`N(q, q̇) + G(q) − τ_cb(q)` there (app/planner/model_terms.py), (7,), N | N·m."""
        self.dtau_dq = np.zeros((n, n))
        """∂τ/∂q of the motor torque `τ = M q̈ + τ_aux` at the last `linearize`'s (q, q̇, q̈),
        (7, 7) (app/robot.py `motor_torque_derivatives`)."""
        self.dtau_dqd = np.zeros((n, n))
        """∂τ/∂q̇ there, (7, 7)."""
        self._cb = np.zeros(n)
        self._lower = np.tri(n, k=-1, dtype=bool)

    def value(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """`y = (f_H, ω_H)` at the joint state (q, q̇, q̈), (6,), eq. (1)."""
        model, data = self._model, self._data
        pin.forwardKinematics(model, data, q, qd, qdd)
        return self._output()

    def linearize(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """`y` at (q, q̇, q̈), and its Jacobians into `dy_dq`, `dy_dqd`, `dy_dqdd`; the mass
        matrix and `τ_aux` at (q, q̇) into `M`, `tau_aux`, the motor torque's Jacobians at
        (q, q̇, q̈) into `dtau_dq`, `dtau_dqd`."""
        model, data, frame = self._model, self._data, self._frame
        pin.computeForwardKinematicsDerivatives(model, data, q, qd, qdd)
        y = self._output()
        dV_dq, dA_dq, dA_dqd, J = pin.getFrameAccelerationDerivatives(model, data, frame, pin.LOCAL)
        v, w = self._v, self._w
        wx, vx = _cross_matrix(w), _cross_matrix(v)
        gx = _cross_matrix(self._R.T @ self._g)
        self.dy_dq[:3] = dA_dq[:3] + wx @ dV_dq[:3] - vx @ dV_dq[3:] - gx @ J[3:]
        self.dy_dq[3:] = dV_dq[3:]
        self.dy_dqd[:3] = dA_dqd[:3] + wx @ J[:3] - vx @ J[3:]
        self.dy_dqd[3:] = J[3:]
        self.dy_dqdd[:3] = J[:3]
        M = pin.crba(model, data, q)
        np.copyto(self.M, M)
        np.copyto(self.M, M.T, where=self._lower)  # crba fills the upper triangle only
        nle = pin.nonLinearEffects(model, data, q, qd)
        np.subtract(nle, self._robot.counterbalance_torque(q, self._cb), out=self.tau_aux)
        self.dtau_dq[:], self.dtau_dqd[:] = self._robot.motor_torque_derivatives(data, q, qd, qdd)
        return y

    def attitude_error(self, q: np.ndarray, R_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rotation vector `e = log(R_ref R_WH(q)ᵀ)` (3,), rad, W axes, that turns the head
        into `R_ref`, and `∂e/∂q = −Jlog(R_ref R_WHᵀ) J_ω` (3, 7) with J_ω the world-aligned
        angular Jacobian (a turn δθ of the head in W gives `log(E Exp(−δθ))`)."""
        model, data, frame = self._model, self._data, self._frame
        pin.computeJointJacobians(model, data, q)
        R = pin.updateFramePlacement(model, data, frame).rotation
        J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[3:]
        E = R_ref @ R.T
        return pin.log3(E), -pin.Jlog3(E) @ J

    def _output(self) -> np.ndarray:
        model, data, frame = self._model, self._data, self._frame
        self._R = pin.updateFramePlacement(model, data, frame).rotation
        velocity = pin.getFrameVelocity(model, data, frame, pin.LOCAL)
        acceleration = pin.getFrameAcceleration(model, data, frame, pin.LOCAL)
        self._v, self._w = v, w = velocity.linear, velocity.angular
        y = np.empty(6)
        y[:3] = acceleration.linear - self._R.T @ self._g
        y[0] += w[1] * v[2] - w[2] * v[1]  # ω × v
        y[1] += w[2] * v[0] - w[0] * v[2]
        y[2] += w[0] * v[1] - w[1] * v[0]
        y[3:] = w
        return y
