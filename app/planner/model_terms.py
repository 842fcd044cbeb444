"""The robot terms one planner tick needs, computed once per tick with Pinocchio.

At the planner's own commanded state `(q^{i-1}, q̇^{i-1})` (never the plant's):

- head pose `p_WH` (m), `R_WH`, and the 6×7 head Jacobian `J = [J_v; J_ω]` in world-aligned
  axes at the head origin (Pinocchio LOCAL_WORLD_ALIGNED): `[v_WH; ω_WH] = J q̇`;
- mass matrix `M(q)` (kg, kg·m, kg·m²), full symmetric;
- `τ_aux = N(q, q̇) + G(q) − τ_cb(q)` (eq. 14, N·m / N): Coriolis, centripetal and gravity terms
  minus the passive counterbalance of axis A2, so that `M q̈ + τ_aux` is the *motor* torque the
  drive limits apply to.

One `crba`, one `nonLinearEffects`, one `computeJointJacobians` and one frame placement per
tick, all written into preallocated arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from app.robot import Robot


class ModelTerms:
    """Pinocchio terms at one state. Call `update(q, qd)`, then read the attributes.

    Attributes (all preallocated, overwritten by each `update`):
        q, qd: the state the terms were computed at, (7,), m|rad and m/s|rad/s.
        M: mass matrix, (7, 7).
        tau_aux: N + G − counterbalance (eq. 14), (7,), N|N·m.
        p_WH: head position in W, (3,), m.
        R_WH: head orientation, (3, 3), maps H coordinates into W.
        J: head Jacobian, (6, 7), rows [v_x, v_y, v_z, ω_x, ω_y, ω_z] in W axes.
    """

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._model = robot.pin_model
        self._data = robot.new_pin_data()
        self._frame = robot.head_frame_id
        n = self._model.nv
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.M = np.zeros((n, n))
        self.tau_aux = np.zeros(n)
        self.p_WH = np.zeros(3)
        self.R_WH = np.eye(3)
        self.J = np.zeros((6, n))
        self._cb = np.zeros(n)
        self._lower = np.tri(n, k=-1, dtype=bool)  # strictly lower triangle

    def update(self, q: np.ndarray, qd: np.ndarray) -> None:
        model, data = self._model, self._data
        self.q[:] = q
        self.qd[:] = qd
        M = pin.crba(model, data, self.q)
        np.copyto(self.M, M)
        np.copyto(self.M, M.T, where=self._lower)  # crba fills the upper triangle only
        nle = pin.nonLinearEffects(model, data, self.q, self.qd)  # eq. 14
        np.subtract(nle, self._robot.counterbalance_torque(self.q, self._cb), out=self.tau_aux)
        pin.computeJointJacobians(model, data, self.q)
        placement = pin.updateFramePlacement(model, data, self._frame)
        self.p_WH[:] = placement.translation
        self.R_WH[:] = placement.rotation
        self.J[:] = pin.getFrameJacobian(model, data, self._frame, pin.LOCAL_WORLD_ALIGNED)
