"""Quaternion helpers of the planner: `[w, x, y, z]` (docs/conventions.md), errors as rotation
vectors.

Orientation errors are log maps (eq. 31 takes them as the angular part of `x_ref − x`), never
Euler differences: `log3(R_ref R^T)` is the rotation vector (rad, W axes) that turns `R` into
`R_ref`, continuous through every attitude and of norm ≤ π.
"""

import numpy as np
import pinocchio as pin


def quaternion_to_matrix(q_wxyz: np.ndarray, out: np.ndarray) -> bool:
    """Write the rotation matrix of the quaternion `[w, x, y, z]` into `out` (3, 3).

    The quaternion need not be unit (it is normalised). Returns False (and leaves `out`
    untouched) when its norm is below 1e-9 or not finite, i.e. when it names no rotation.
    """
    w, x, y, z = q_wxyz.tolist()
    norm2 = w * w + x * x + y * y + z * z
    if not (1e-18 < norm2 < float("inf")):  # also False for NaN
        return False
    k = 2.0 / norm2  # normalises without a square root
    out[:] = (
        (1.0 - k * (y * y + z * z), k * (x * y - w * z), k * (x * z + w * y)),
        (k * (x * y + w * z), 1.0 - k * (x * x + z * z), k * (y * z - w * x)),
        (k * (x * z - w * y), k * (y * z + w * x), 1.0 - k * (x * x + y * y)),
    )
    return True


def rotation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector `log3(R_ref R^T)` (3,), rad, in W axes: R_ref = exp(e) R."""
    return pin.log3(R_ref @ R.T)
