"""Head IMU: MuJoCo's sensors at the head site H, read out in the project's conventions.

- `head_accel` (accelerometer): specific force f_H = R_WHᵀ·(a − g), m/s², the sign of
  docs/conventions.md (MuJoCo's accelerometer sign: (0, 0, +9.81) at rest upright).
- `head_gyro` (gyro): ω_H, angular velocity of H relative to W (inertial) in H axes, rad/s.
- `head_pos` (framepos): p_WH, m.  `head_quat` (framequat): q_WH, [w, x, y, z].

MuJoCo computes position and velocity sensors in `mj_step1` and acceleration sensors in
`mj_step2`; the plant calls them in that order, so after a tick the pose and gyro describe the
state at the end of the tick and the accelerometer the acceleration of the last substep.
"""

from __future__ import annotations

import mujoco
import numpy as np

SENSORS = ("head_accel", "head_gyro", "head_pos", "head_quat")


class HeadImu:
    """Reads the head sensors out of `MjData.sensordata`.

    Args:
        mj_model: The MuJoCo model holding the four sensors named in `SENSORS`.
    """

    def __init__(self, mj_model: mujoco.MjModel) -> None:
        slices = []
        for name in SENSORS:
            sensor = mj_model.sensor(name)
            slices.append(slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0])))
        self._accel, self._gyro, self._pos, self._quat = slices

    def specific_force(self, data: mujoco.MjData) -> np.ndarray:
        """f_H, shape (3,), m/s² (a copy)."""
        return data.sensordata[self._accel].copy()

    def angular_velocity(self, data: mujoco.MjData) -> np.ndarray:
        """ω_H, shape (3,), rad/s (a copy)."""
        return data.sensordata[self._gyro].copy()

    def pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(p_WH (3,) m, q_WH (4,) [w, x, y, z] unit), copies."""
        return data.sensordata[self._pos].copy(), data.sensordata[self._quat].copy()
