"""The simulator robot: a KR 500-class arm on a linear axis carrying the seat cell.

One model file, ``robot/kr500_cell.xml``, is loaded by both MuJoCo (the plant) and Pinocchio
(the planner); the speed, acceleration and torque limits and the A2 counterbalance live beside
it in ``robot/limits.toml``. Axis order: ``q[0]`` linear axis (m), ``q[1..6]`` A1–A6 (rad).

The dynamics of eq. 10, as the drives see them::

    tau_motor = M(q) q̈ + N(q, q̇) + G(q) − tau_cb(q₂)              (eq. 10)

with ``M`` including the rotor armature (Pinocchio's ``crba``/``rnea`` and MuJoCo's ``qM`` both
do) and ``tau_cb`` the A2 counterbalance, a generalized force that the plant applies to MuJoCo
(``qfrc_applied``) and the planner subtracts (``motor_torque``). Joint damping and friction are
zero in the MJCF (checked at load), so MuJoCo's passive forces add nothing that Pinocchio's
``nle`` lacks.
"""

import functools
import pathlib
import tomllib
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from app.errors import ConfigError

ROBOT_DIR = pathlib.Path(__file__).resolve().parent.parent / "robot"
MJCF_PATH = ROBOT_DIR / "kr500_cell.xml"
LIMITS_PATH = ROBOT_DIR / "limits.toml"
HEAD = "head"
HOME_KEY = "home"
A2 = 2  # index of A2 in q


@dataclass(frozen=True)
class Limits:
    """Joint limits, each shape (7,), SI (m, rad, m/s, rad/s, m/s², rad/s², N, N·m).

    Positions from the MJCF joint ranges; speed, acceleration and torque from
    ``robot/limits.toml``, symmetric: ``qd_min = −qd_max`` (eqs. 15–16, 12–13).
    """

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    tau_max: np.ndarray


@dataclass(frozen=True)
class Counterbalance:
    """A2 counterbalance: ``tau_cb(θ₂) = −torque_horizontal · cos θ₂`` on A2, N·m.

    Zero with the upper arm vertical (θ₂ = −π/2), ``−torque_horizontal`` with it horizontal
    (θ₂ = 0): it lifts the arm, against gravity's pull.
    """

    torque_horizontal: float
    """Counterbalance torque with the upper arm horizontal, N·m (≥ 0)."""

    def torque(self, theta2: float | np.ndarray) -> float | np.ndarray:
        """Generalized force on A2 at angle ``theta2`` (rad; or an array of angles), N·m."""
        return -self.torque_horizontal * np.cos(theta2)

    def stiffness(self, theta2: float) -> float:
        """``∂tau_cb/∂θ₂ = torque_horizontal · sin θ₂``, N·m/rad."""
        return self.torque_horizontal * np.sin(theta2)


@dataclass(frozen=True)
class Robot:
    """The loaded robot: Pinocchio and MuJoCo models of the same MJCF, limits, head frame."""

    mjcf_path: pathlib.Path
    pin_model: pin.Model
    mj_model: mujoco.MjModel
    limits: Limits
    counterbalance: Counterbalance
    head_frame_id: int
    """Pinocchio frame id of the head site (frame H, docs/conventions.md#frames-units-signs)."""
    head_site_id: int
    """MuJoCo site id of the head."""
    q_home: np.ndarray
    """(7,) home pose, the default posture of eq. 33 (`planner.q_posture`): cell upright, pilot
    facing +x of W, q_WH = identity."""
    joint_names: tuple[str, ...]
    _data: pin.Data
    """Scratch data of ``head_pose`` (not thread-safe; use ``new_pin_data`` elsewhere)."""

    def new_pin_data(self) -> pin.Data:
        """A fresh Pinocchio data for this model (one per thread / per user)."""
        return self.pin_model.createData()

    def head_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Head pose at ``q``: position ``p_WH`` (3,) in m and unit quaternion ``q_WH`` (4,)
        ``[w, x, y, z]`` with ``w ≥ 0``, mapping H coordinates into W."""
        pin.forwardKinematics(self.pin_model, self._data, q)
        placement = pin.updateFramePlacement(self.pin_model, self._data, self.head_frame_id)
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
        quat = np.array([w, x, y, z])
        if w < 0.0:
            quat = -quat
        return placement.translation.copy(), quat

    def counterbalance_torque(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(7,) generalized force of the A2 counterbalance at ``q``, N·m at index 2, zero
        elsewhere. Applied to MuJoCo by the plant, subtracted in ``motor_torque``."""
        tau = np.zeros(7) if out is None else out
        tau[:] = 0.0
        tau[A2] = self.counterbalance.torque(q[A2])
        return tau

    def motor_torque(
        self, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> np.ndarray:
        """(7,) force/torque the drives must deliver (N, N·m):
        ``rnea(q, q̇, q̈) − tau_cb(q)`` (eq. 10, armature included)."""
        return self.motor_torques(data, np.stack([q, qd, qdd])[None], np.empty((1, q.size)))[0]

    def motor_torque_derivatives(
        self, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(∂τ/∂q, ∂τ/∂q̇)`` of ``motor_torque`` at (q, q̇, q̈), each (7, 7), N/m | N·m/rad
        and N·s/m | N·m·s/rad: Pinocchio's RNEA derivatives, the counterbalance's stiffness
        taken off ∂τ_2/∂q_2. Copies (``data``'s own arrays are overwritten by its next use)."""
        pin.computeRNEADerivatives(self.pin_model, data, q, qd, qdd)
        dtau_dq = data.dtau_dq.copy()
        dtau_dq[A2, A2] -= self.counterbalance.stiffness(q[A2])
        return dtau_dq, data.dtau_dv.copy()

    def motor_torques(self, data: pin.Data, rows: np.ndarray, out: np.ndarray) -> np.ndarray:
        """`motor_torque` of each state (q, q̇, q̈) of `rows`, shape (n, 3, 7), written into `out`,
        shape (n, 7), and returned."""
        model = self.pin_model
        for j in range(len(out)):
            out[j] = pin.rnea(model, data, rows[j, 0], rows[j, 1], rows[j, 2])
        out[:, A2] -= self.counterbalance.torque(rows[:, 0, A2])
        return out


def _read_limits(joint_names: tuple[str, ...], q_min: np.ndarray, q_max: np.ndarray) -> Limits:
    with LIMITS_PATH.open("rb") as f:
        table = tomllib.load(f)

    def column(key: str) -> np.ndarray:
        return np.array([float(table[name][key]) for name in joint_names])

    return Limits(
        q_min=q_min.copy(),
        q_max=q_max.copy(),
        qd_max=column("qd_max"),
        qdd_max=column("qdd_max"),
        tau_max=column("tau_max"),
    )


def _read_counterbalance() -> Counterbalance:
    with LIMITS_PATH.open("rb") as f:
        table = tomllib.load(f)["a2_counterbalance"]
    return Counterbalance(torque_horizontal=float(table["torque_horizontal"]))


@functools.cache
def load_robot() -> Robot:
    """Load the model once: Pinocchio and MuJoCo from the same MJCF, limits from limits.toml.

    Pinocchio's gravity is set from the MJCF's ``<option gravity>`` (its parser leaves 9.81).
    Writes ``tau_max`` into MuJoCo's actuator ctrlrange and forcerange and into Pinocchio's
    ``effortLimit`` (with ``velocityLimit = qd_max``), so neither model file duplicates them.
    """
    mj_model = mujoco.MjModel.from_xml_path(str(MJCF_PATH))
    pin_model = pin.buildModelFromMJCF(str(MJCF_PATH))
    joint_names = tuple(mj_model.joint(i).name for i in range(mj_model.njnt))
    if tuple(pin_model.names[1:]) != joint_names:
        raise ConfigError(f"joint order differs: MuJoCo {joint_names}, Pinocchio {pin_model.names}")
    if np.any(mj_model.dof_damping != 0.0) or np.any(mj_model.dof_frictionloss != 0.0):
        raise ConfigError(f"{MJCF_PATH}: joint damping and frictionloss must be zero (module doc)")
    limits = _read_limits(joint_names, mj_model.jnt_range[:, 0], mj_model.jnt_range[:, 1])

    actuated = tuple(mj_model.joint(mj_model.actuator_trnid[i, 0]).name for i in range(mj_model.nu))
    if actuated != joint_names:
        raise ConfigError(f"actuators {actuated} must drive the joints {joint_names} in order")
    mj_model.actuator_ctrlrange[:] = np.column_stack([-limits.tau_max, limits.tau_max])
    mj_model.actuator_forcerange[:] = mj_model.actuator_ctrlrange
    mj_model.actuator_ctrllimited[:] = 1
    mj_model.actuator_forcelimited[:] = 1
    pin_model.gravity.linear = mj_model.opt.gravity.copy()  # the MJCF's <option gravity>, for both
    pin_model.effortLimit = limits.tau_max.copy()
    pin_model.velocityLimit = limits.qd_max.copy()

    return Robot(
        mjcf_path=MJCF_PATH,
        pin_model=pin_model,
        mj_model=mj_model,
        limits=limits,
        counterbalance=_read_counterbalance(),
        head_frame_id=pin_model.getFrameId(HEAD),
        head_site_id=mj_model.site(HEAD).id,
        q_home=mj_model.key(HOME_KEY).qpos.copy(),
        joint_names=joint_names,
        _data=pin_model.createData(),
    )
