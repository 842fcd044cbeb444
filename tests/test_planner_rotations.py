"""Quaternion helpers: matrix of [w, x, y, z] (normalising), rotation-vector errors."""

import numpy as np
import pinocchio as pin

from app.planner.rotations import quaternion_to_matrix, rotation_error


def test_quaternion_to_matrix_matches_pinocchio_and_normalises():
    q = np.array([0.3, -0.5, 0.7, 0.1])
    out = np.zeros((3, 3))
    assert quaternion_to_matrix(3.0 * q, out)
    w, x, y, z = q / np.linalg.norm(q)
    np.testing.assert_allclose(out, pin.Quaternion(w, x, y, z).matrix(), atol=1e-14)


def test_zero_or_nonfinite_quaternion_names_no_rotation():
    out = np.eye(3)
    assert not quaternion_to_matrix(np.zeros(4), out)
    assert not quaternion_to_matrix(np.array([np.inf, 0.0, 0.0, 0.0]), out)
    np.testing.assert_array_equal(out, np.eye(3))


def test_rotation_error_is_the_rotation_vector_from_R_to_R_ref():
    R = pin.exp3(np.array([0.2, -0.1, 0.4]))
    e = np.array([0.3, 0.5, -0.2])
    np.testing.assert_allclose(rotation_error(pin.exp3(e) @ R, R), e, atol=1e-12)
