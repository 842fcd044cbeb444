"""Joint reference: the quintic reproduces a quintic exactly; the hold brake stops within limits."""

from __future__ import annotations

import numpy as np

from app.plant.reference import JointReference

DT = 0.004
N = 4
BRAKE = np.array([1.0, 2.0, 2.0, 2.0, 4.0, 4.0, 4.0])


def quintic(t: float, c: np.ndarray) -> np.ndarray:
    """Rows (q, q̇, q̈) at time t of Σ c_m t^m, c of shape (6, 7)."""
    m = np.arange(6)
    q = (t**m) @ c
    qd = (m[1:] * t ** (m[1:] - 1)) @ c[1:]
    qdd = (m[2:] * (m[2:] - 1) * t ** (m[2:] - 2)) @ c[2:]
    return np.stack([q, qd, qdd])


def test_follow_reproduces_a_quintic_at_every_substep() -> None:
    rng = np.random.default_rng(7)
    c = rng.normal(size=(6, 7)) * np.array([1.0, 1.0, 10.0, 1e3, 1e5, 1e7])[:, None]
    start = quintic(0.0, c)
    reference = JointReference(start[0], DT, N, BRAKE)
    reference.state[:] = start
    end = quintic(DT, c)
    reference.follow(end[0], end[1], end[2])
    for j in range(N):
        expected = quintic(j * DT / N, c)
        np.testing.assert_allclose(reference.substeps[j], expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(reference.state, end)


def test_hold_from_rest_keeps_the_position() -> None:
    q0 = np.linspace(-1.0, 1.0, 7)
    reference = JointReference(q0, DT, N, BRAKE)
    reference.hold()
    for j in range(N):
        np.testing.assert_array_equal(reference.substeps[j], [q0, np.zeros(7), np.zeros(7)])
    np.testing.assert_array_equal(reference.state[0], q0)


def test_hold_brakes_all_joints_together_within_the_rate() -> None:
    q0 = np.zeros(7)
    v0 = np.array([0.5, -0.3, 0.2, 0.0, 1.0, -1.0, 0.1])
    reference = JointReference(q0, DT, N, BRAKE)
    reference.state[1] = v0
    t_stop = np.max(np.abs(v0) / BRAKE)  # 0.5 s, set by the linear axis
    ticks = int(np.ceil(t_stop / DT)) + 5
    speeds = []
    for _ in range(ticks):
        reference.hold()
        assert np.all(np.abs(reference.substeps[:, 2]) <= BRAKE + 1e-12)
        speeds.append(reference.state[1].copy())
    speeds = np.array(speeds)
    stopped = np.all(speeds == 0.0, axis=1)
    first = int(np.argmax(stopped))
    assert abs(first * DT + DT - t_stop) < DT, f"stopped after {first + 1} ticks, expected {t_stop}"
    assert stopped[first:].all()
    # speeds stay proportional to v0: the joint-space direction of motion is kept
    ratio = speeds[first // 2] / np.where(v0 == 0.0, 1.0, v0)
    np.testing.assert_allclose(ratio[v0 != 0.0], ratio[0], rtol=1e-9)
    np.testing.assert_allclose(reference.state[0], v0 * t_stop / 2.0, atol=1e-12)
