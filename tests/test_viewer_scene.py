"""Scene pieces: closed outward meshes of the right size, links posed by forward kinematics,
the ghost placed by a head pose."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import viser

from app.robot import load_robot
from app.viewer.scene import (
    TRAIL_SAMPLES,
    TRAIL_SCALE,
    TRAIL_SECONDS,
    FlightPathTrail,
    Ghost,
    RobotLinks,
    box_mesh,
    capsule_mesh,
    ellipsoid_mesh,
    geom_mesh,
    revolved_mesh,
    rotation,
    visible_geoms,
)


def volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume (divergence theorem): positive when every triangle faces outward."""
    a, b, c = (vertices[faces[:, i]].astype(float) for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def is_closed(faces: np.ndarray) -> bool:
    """Every directed edge appears once and its reverse once: a closed, consistently oriented
    surface."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    forward = {tuple(e) for e in edges.tolist()}
    return len(forward) == len(edges) and all((b, a) in forward for a, b in forward)


@pytest.mark.parametrize(
    ("mesh", "expected"),
    [
        (box_mesh(np.array([0.1, 0.2, 0.3])), 8 * 0.1 * 0.2 * 0.3),
        (revolved_mesh(np.array([0.2, 0.2]), np.array([-0.5, 0.5])), math.pi * 0.04),
        (capsule_mesh(0.2, 0.5), math.pi * 0.04 * 1.0 + 4 / 3 * math.pi * 0.008),
        (ellipsoid_mesh(np.array([0.1, 0.2, 0.3])), 4 / 3 * math.pi * 0.006),
    ],
    ids=["box", "cylinder", "capsule", "ellipsoid"],
)
def test_meshes_are_closed_outward_and_of_the_right_volume(mesh, expected):
    vertices, faces = mesh
    assert is_closed(faces)
    assert volume(vertices, faces) == pytest.approx(expected, rel=0.05)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def server():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


def test_every_visible_geom_of_the_model_is_drawn(robot):
    model = robot.mj_model
    drawn = visible_geoms(model)
    planes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    assert len(drawn) == model.ngeom - len(planes), "every geom but the floor plane"
    assert all(geom_mesh(model, g) is not None for g in drawn)


def test_links_follow_forward_kinematics(robot, server):
    links = RobotLinks(server.scene, robot.mj_model, list(robot.joint_names))
    q = np.asarray(robot.q_home, float) + [1.5, 0.4, -0.2, 0.3, 0.5, -0.4, 0.7]
    links.update(q)
    data = mujoco.MjData(robot.mj_model)
    data.qpos[:7] = q
    mujoco.mj_kinematics(robot.mj_model, data)
    for body, frame in links.frames.items():
        np.testing.assert_allclose(frame.position, data.xpos[body], atol=1e-9)
        np.testing.assert_allclose(frame.wxyz, data.xquat[body], atol=1e-9)
    p_WH, q_WH = robot.head_pose(q)
    p_site, q_site = links.site_pose(robot.head_site_id)
    np.testing.assert_allclose(p_site, p_WH, atol=1e-6)
    assert abs(np.dot(q_site, q_WH)) == pytest.approx(1.0, abs=1e-6)


def test_ghost_at_the_head_pose_covers_the_cell(robot, server):
    """The ghost built at home and placed at the head pose of another posture puts each of its
    geoms where the model's own geom is in that posture."""
    links = RobotLinks(server.scene, robot.mj_model, list(robot.joint_names))
    links.update(np.asarray(robot.q_home, float))
    ghost = Ghost(server.scene, links, robot.head_site_id)
    q = np.asarray(robot.q_home, float) + [-2.0, 0.8, 0.3, -0.4, 1.0, 0.6, -1.2]
    links.update(q)
    ghost.update(*links.site_pose(robot.head_site_id))
    R_WH, p_WH = rotation(ghost.frame.wxyz), np.asarray(ghost.frame.position)
    assert len(ghost.parts) >= 10, "flange, cell structure, seat and pilot"
    for geom, handle in ghost.parts.items():
        np.testing.assert_allclose(p_WH + R_WH @ handle.position, links.data.geom_xpos[geom],
                                   atol=1e-6)  # fmt: skip


def test_trail_ends_at_the_model_and_shows_the_path_scaled(server):
    anchor = (-2.5, -1.5, 3.2)
    trail = FlightPathTrail(server.scene, position=anchor)
    period = TRAIL_SECONDS / TRAIL_SAMPLES
    for k in range(30):  # 30 samples of a climb to the north-west, one per period (and between)
        t = k * period
        trail.update(t, (100.0 * k, 50.0 * k, 20.0 * k))
        trail.update(t + 0.4 * period, (1e6, 1e6, 1e6))  # between samples: not kept
    segments = trail.segments()
    assert segments.shape == (TRAIL_SAMPLES - 1, 2, 3)
    np.testing.assert_allclose(segments[-1, 1], anchor, atol=1e-5)
    oldest = np.asarray(anchor) + TRAIL_SCALE * np.array([-2900.0, -1450.0, -580.0])
    np.testing.assert_allclose(segments[0, 0], oldest, atol=1e-4)
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    assert np.count_nonzero(lengths > 1e-6) == 29, "29 segments between 30 points"
    np.testing.assert_allclose(trail.handle.points, segments)
    trail.clear()
    trail.update(100.0, (5.0, 5.0, 5.0))
    assert np.abs(trail.segments() - np.asarray(anchor)).max() < 1e-5, "cleared"


def test_trail_keeps_only_the_last_seconds(server):
    trail = FlightPathTrail(server.scene)
    period = TRAIL_SECONDS / TRAIL_SAMPLES
    for k in range(3 * TRAIL_SAMPLES):
        trail.update(k * period, (float(k), 0.0, 0.0))
    span = trail.segments()[-1, 1, 0] - trail.segments()[0, 0, 0]
    assert span == pytest.approx((TRAIL_SAMPLES - 1) * TRAIL_SCALE, rel=1e-4)
