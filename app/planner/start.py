"""The start position: the robot at rest with its head at the first reference (docs/planner.md).

A run starts in steady flight and the washout at the steady state of its first cue, the cell
already tilted for that cue (docs/washout.md): a trimmed T-38 flies 2–4° nose up, so its pilot
leans back by as much. Started at home instead, the robot would first have to tilt the cell, a
pitch the aircraft's pilot never feels. The planner and the plant therefore start at rest at the
joint position whose head pose is the first reference, found by damped least squares from home:

    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,   e = (p_ref − p, log(R_ref Rᵀ))           (W axes, m and rad)

with the planner's head Jacobian J, iterated until |e| < `TOLERANCE`, each iterate clipped into
the joint range. From home the step of least norm keeps the redundant linear axis and the
posture near home (eq. 33's q_ref).
"""

from __future__ import annotations

import numpy as np

from app.planner.model_terms import ModelTerms
from app.planner.rotations import quaternion_to_matrix, rotation_error
from app.robot import Robot

TOLERANCE = 1e-10
"""Norm of the pose error (m and rad) at which the iteration stops."""
ITERATIONS = 100
"""Most iterations; a reference out of reach ends at the nearest pose found."""
DAMPING = 1e-3
"""λ, m and rad: keeps the step bounded near singular poses."""


def start_position(robot: Robot, p_WH: np.ndarray, q_WH: np.ndarray) -> np.ndarray:
    """Joint position (7,), m and rad, inside the joint range, whose head pose is the position
    p_WH (m, in W) and orientation q_WH ([w, x, y, z], H into W), or the nearest found."""
    R_ref = np.eye(3)
    if not quaternion_to_matrix(np.asarray(q_WH, float), R_ref):
        raise ValueError(f"start orientation q_WH = {q_WH!r} is not a quaternion")
    terms = ModelTerms(robot)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    q, zero, error = robot.q_home.copy(), np.zeros_like(robot.q_home), np.zeros(6)
    for _ in range(ITERATIONS):
        terms.update(q, zero)
        error[:3] = np.asarray(p_WH, float) - terms.p_WH
        error[3:] = rotation_error(R_ref, terms.R_WH)
        if np.linalg.norm(error) < TOLERANCE:
            break
        J = terms.J
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + DAMPING**2 * np.eye(6), error), lo, hi)
    return q
