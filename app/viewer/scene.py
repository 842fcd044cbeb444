"""The 3D scene of the viewer: floor and rail, the robot's links, the cell and pilot, the ghost of
the reference head pose, and the aircraft's attitude and flight-path trail.

Every piece is a small class that adds its nodes to a `viser.SceneApi` once and then only moves
them (`update`), so a frame sends a handful of poses, never geometry.

The robot, its rail, the cell and the pilot are drawn from the MuJoCo model's own geoms (boxes,
spheres, ellipsoids, capsules, cylinders, meshes; planes are the floor and are skipped): each
body is a scene frame posed from `mj_kinematics`, each geom a mesh fixed in its body at
`geom_pos`, `geom_quat` (MuJoCo: capsules and cylinders along the geom's z axis,
`size = (radius, half-length)`; boxes `size` = half extents). So the viewer follows the model file.

Frames (docs/conventions.md): world W z up; head H FLU; poses are `(p_WH [m], q_WH [w, x, y, z])`.
The aircraft display draws the local-level frame L (x north, y west, z up) with W's axes, so a
level aircraft heading north points along +x of the hall.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import viser

ROBOT_PREFIX = "/robot"
CYLINDER_SEGMENTS = 24
"""Facets around a cylinder or capsule."""
SPHERE_RINGS = 8
"""Latitude rings of a sphere or capsule cap."""
AIRCRAFT_POSITION_M = (-2.5, -1.5, 3.2)
"""Where in the hall the aircraft attitude model floats (beside the rail), m."""
TRAIL_SCALE = 1e-3
"""Flight-path trail: m in the hall per m flown (a 2 km loop is 2 m tall)."""
TRAIL_SECONDS = 40.0
"""Flight-path trail: how far back it reaches, s of flight (a loop takes about 38 s)."""
TRAIL_SAMPLES = 200
"""Flight-path trail: points kept (one every TRAIL_SECONDS / TRAIL_SAMPLES of flight)."""
TRAIL_WIDTH_PX = 6.0
"""Flight-path trail: line width on screen, px (the same near and far)."""
TRAIL_COLOR_NEW = (0, 40, 200)
TRAIL_COLOR_OLD = (200, 220, 245)
GHOST_COLOR = (60, 220, 120)
GHOST_OPACITY = 0.35


def rgb(rgba: np.ndarray) -> tuple[int, int, int]:
    """0–255 RGB of a MuJoCo 0–1 RGBA."""
    return tuple(int(round(255 * float(c))) for c in rgba[:3])  # type: ignore[return-value]


def box_mesh(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8, 3) and triangles (12, 3) of a box of half extents `half` (m), centred."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
            [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
            [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
        ],
        np.uint32,
    )  # fmt: skip
    return (signs * half).astype(np.float32), faces


def revolved_mesh(radius: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A surface of revolution about z through the profile points (radius_i, z_i), closed at
    both ends with a centre vertex (m)."""
    n_ring, n_seg = len(radius), CYLINDER_SEGMENTS
    phi = np.linspace(0.0, 2 * np.pi, n_seg, endpoint=False)
    ring = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    rings = np.concatenate(
        [np.column_stack([r * ring, np.full(n_seg, zi)]) for r, zi in zip(radius, z, strict=True)]
    )
    bottom, top = n_ring * n_seg, n_ring * n_seg + 1
    vertices = np.vstack([rings, [0.0, 0.0, z[0]], [0.0, 0.0, z[-1]]])
    faces = []
    for i in range(n_ring - 1):
        for j in range(n_seg):
            a, b = i * n_seg + j, i * n_seg + (j + 1) % n_seg
            faces += [[a, b, b + n_seg], [a, b + n_seg, a + n_seg]]
    last = (n_ring - 1) * n_seg
    for j in range(n_seg):
        faces += [[bottom, (j + 1) % n_seg, j], [top, last + j, last + (j + 1) % n_seg]]
    return vertices.astype(np.float32), np.array(faces, np.uint32)


def sphere_profile(radius: float, z0: float, z1: float, upper: bool) -> tuple[np.ndarray, ...]:
    """Profile of a hemisphere cap of `radius` (m) from its equator at z0 towards z1."""
    theta = np.linspace(0.0, np.pi / 2, SPHERE_RINGS)[1:-1]
    if not upper:
        theta = theta[::-1]
    r = radius * np.cos(theta)
    z = (z1 + radius * np.sin(theta)) if upper else (z0 - radius * np.sin(theta))
    return r, z


def capsule_mesh(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z: a cylinder of `half_length` (m) either side of 0 with hemisphere caps."""
    r_lo, z_lo = sphere_profile(radius, -half_length, half_length, upper=False)
    r_hi, z_hi = sphere_profile(radius, -half_length, half_length, upper=True)
    r = np.concatenate([r_lo, [radius, radius], r_hi])
    z = np.concatenate([z_lo, [-half_length, half_length], z_hi])
    vertices, faces = revolved_mesh(r, z)
    vertices[-2:, 2] = (-half_length - radius, half_length + radius)  # the poles
    return vertices, faces


def ellipsoid_mesh(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An ellipsoid of semi-axes `half` (m): a unit sphere of revolution scaled per axis."""
    theta = np.linspace(-np.pi / 2, np.pi / 2, 2 * SPHERE_RINGS)[1:-1]
    vertices, faces = revolved_mesh(np.cos(theta), np.sin(theta))
    vertices[-2:, 2] = (-1.0, 1.0)
    return (vertices * half).astype(np.float32), faces


def geom_mesh(model: mujoco.MjModel, geom_id: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices and triangles of geom `geom_id` in its own frame (m), None for a plane or a type
    the viewer does not draw."""
    kind, size = int(model.geom_type[geom_id]), model.geom_size[geom_id]
    g = mujoco.mjtGeom
    if kind == g.mjGEOM_BOX:
        return box_mesh(size)
    if kind == g.mjGEOM_SPHERE:
        return ellipsoid_mesh(np.full(3, size[0]))
    if kind == g.mjGEOM_ELLIPSOID:
        return ellipsoid_mesh(size)
    if kind == g.mjGEOM_CAPSULE:
        return capsule_mesh(float(size[0]), float(size[1]))
    if kind == g.mjGEOM_CYLINDER:
        h = float(size[1])
        return revolved_mesh(np.array([size[0], size[0]]), np.array([-h, h]))
    if kind == g.mjGEOM_MESH:
        mesh = int(model.geom_dataid[geom_id])
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        vertices = model.mesh_vert[v0 : v0 + nv].astype(np.float32)
        return vertices, model.mesh_face[f0 : f0 + nf].astype(np.uint32)
    return None


def geom_color(model: mujoco.MjModel, geom_id: int) -> tuple[tuple[int, int, int], float]:
    """RGB (0–255) and opacity of a geom: its material's colour if it has one, else its own."""
    mat = int(model.geom_matid[geom_id])
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom_id]
    return rgb(rgba), float(rgba[3])


def visible_geoms(model: mujoco.MjModel, bodies=None) -> list[int]:
    """Geoms the viewer draws (of `bodies` if given): groups 0–2 (MuJoCo hides 3–5 by default),
    not fully transparent, not planes."""
    return [
        g
        for g in range(model.ngeom)
        if model.geom_group[g] <= 2
        and model.geom_rgba[g][3] > 0.0
        and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE
        and (bodies is None or int(model.geom_bodyid[g]) in bodies)
    ]


def add_geom(
    scene: viser.SceneApi,
    name: str,
    model: mujoco.MjModel,
    geom: int,
    position,
    wxyz,
    color=None,
    opacity: float | None = None,
) -> viser.MeshHandle | None:
    """Add geom `geom` as a mesh at `position`, `wxyz` in its parent node, in its own colour
    unless `color` (0–255 RGB) and `opacity` are given."""
    mesh = geom_mesh(model, geom)
    if mesh is None:
        return None
    own_color, own_opacity = geom_color(model, geom)
    opacity = own_opacity if opacity is None else opacity
    return scene.add_mesh_simple(name, *mesh, color=own_color if color is None else color,
                          opacity=None if opacity >= 1.0 else opacity, flat_shading=True,
                          position=position, wxyz=wxyz)  # fmt: skip


class RobotLinks:
    """Every visible geom of the model (rail, links, cell, seat, pilot), one scene frame per
    body, posed by forward kinematics.

    `update(q)` sets the 7 joint positions (q[0] linear axis m, q[1..6] A1–A6 rad; the model's
    joints in `joint_names` order), runs `mj_kinematics` and moves each body frame.
    """

    def __init__(self, scene: viser.SceneApi, model: mujoco.MjModel, joint_names: list[str]):
        self.model, self.data = model, mujoco.MjData(model)
        self.qpos_adr = np.array([model.joint(name).qposadr[0] for name in joint_names])
        self.frames: dict[int, viser.FrameHandle] = {}
        for geom in visible_geoms(model):
            body = int(model.geom_bodyid[geom])
            if body not in self.frames:
                self.frames[body] = scene.add_frame(f"{ROBOT_PREFIX}/body{body}", show_axes=False)
            add_geom(scene, f"{ROBOT_PREFIX}/body{body}/geom{geom}", model, geom,
                     model.geom_pos[geom], model.geom_quat[geom])  # fmt: skip

    def update(self, q: np.ndarray) -> None:
        self.data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        for body, frame in self.frames.items():
            frame.position = self.data.xpos[body]
            frame.wxyz = self.data.xquat[body]

    def site_pose(self, site: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and orientation [w, x, y, z] in W of a site, at the last `update`."""
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[site])
        return self.data.site_xpos[site].copy(), quat


def rigid_subtree(model: mujoco.MjModel, body: int) -> set[int]:
    """`body` and every descendant welded to it (no joint in between)."""
    out = {body}
    for b in range(body + 1, model.nbody):
        if int(model.body_parentid[b]) in out and model.body_jntnum[b] == 0:
            out.add(b)
    return out


class Ghost:
    """A translucent copy of the cell (every geom welded to the head site's body: flange, cell
    structure, seat, pilot) placed by a head pose: the washout's reference head pose.

    The geoms' poses relative to H are taken once from `links` (any posture: they are rigid).
    """

    def __init__(self, scene: viser.SceneApi, links: RobotLinks, head_site: int,
                 color=GHOST_COLOR, opacity: float = GHOST_OPACITY):  # fmt: skip
        model, data = links.model, links.data
        self.frame = scene.add_frame("/ghost", axes_length=0.3, axes_radius=0.01)
        p_WH, q_WH = links.site_pose(head_site)
        q_HW = np.empty(4)
        mujoco.mju_negQuat(q_HW, q_WH)
        R_HW = rotation(q_WH).T
        self.parts: dict[int, viser.MeshHandle] = {}
        """Geom id -> its translucent copy, posed in H."""
        for geom in visible_geoms(model, rigid_subtree(model, int(model.site_bodyid[head_site]))):
            q_WG, q_HG = np.empty(4), np.empty(4)
            mujoco.mju_mat2Quat(q_WG, data.geom_xmat[geom])
            mujoco.mju_mulQuat(q_HG, q_HW, q_WG)
            self.parts[geom] = add_geom(scene, f"/ghost/geom{geom}", model, geom,
                                        R_HW @ (data.geom_xpos[geom] - p_WH), q_HG,
                                        color=color, opacity=opacity)  # fmt: skip
        self.update(p_WH, q_WH)

    def update(self, p_WH, q_WH) -> None:
        self.frame.position = p_WH
        self.frame.wxyz = q_WH


class Floor:
    """The hall floor: a grid of 1 m cells along the rail (the rail itself is in the model)."""

    def __init__(self, scene: viser.SceneApi, rail_min_m: float, rail_max_m: float):
        scene.add_grid("/floor", width=rail_max_m - rail_min_m + 12.0, height=12.0,
                       cell_size=1.0, section_size=5.0,
                       position=((rail_min_m + rail_max_m) / 2, 0.0, 0.0))  # fmt: skip


class AircraftAttitude:
    """A small aircraft (nose +x, left wing +y, fin +z: the A frame, FLU) floating at a fixed
    point of the hall, rotated by the cue's attitude q_LA, above a horizon disc (L's x-y plane)."""

    def __init__(self, scene: viser.SceneApi, position=AIRCRAFT_POSITION_M):
        scene.add_grid("/aircraft_horizon", width=3.0, height=3.0, cell_size=0.5,
                       section_size=1.5, position=position, plane_color=(150, 190, 240),
                       plane_opacity=0.3)  # fmt: skip
        self.frame = scene.add_frame("/aircraft", show_axes=False, position=position)
        parts = {
            "fuselage": (np.array([0.7, 0.08, 0.08]), (0.0, 0.0, 0.0), (200, 200, 205)),
            "wing": (np.array([0.15, 0.75, 0.02]), (0.05, 0.0, 0.0), (220, 60, 50)),
            "stabiliser": (np.array([0.08, 0.28, 0.015]), (-0.6, 0.0, 0.0), (220, 60, 50)),
            "fin": (np.array([0.1, 0.015, 0.18]), (-0.6, 0.0, 0.18), (60, 60, 70)),
        }
        for part, (half, offset, color) in parts.items():
            scene.add_mesh_simple(f"/aircraft/{part}", *box_mesh(half), color=color,
                                  flat_shading=True, position=offset)  # fmt: skip

    def update(self, q_LA) -> None:
        self.frame.wxyz = q_LA


class FlightPathTrail:
    """The aircraft's flight path over the last `TRAIL_SECONDS`, scaled by `TRAIL_SCALE` and drawn
    behind the attitude model (L drawn with W's axes, like the model), so the figure being flown
    can be seen: a line from the oldest point (pale) to the aircraft (blue).

    `update(t_s, position_L)` takes the cue's time (s) and position (m, L); it keeps one point
    every TRAIL_SECONDS / TRAIL_SAMPLES of flight and moves the line so that its newest point is
    at the model. Unfilled points sit at the newest one (zero-length segments)."""

    def __init__(self, scene: viser.SceneApi, position=AIRCRAFT_POSITION_M,
                 scale: float = TRAIL_SCALE):  # fmt: skip
        self.anchor, self.scale = np.asarray(position, float), scale
        self.period_s = TRAIL_SECONDS / TRAIL_SAMPLES
        self.points_L = np.zeros((TRAIL_SAMPLES, 3))
        """Ring buffer of positions in L, m."""
        self.count = 0
        self.last_slot = -1
        """Index of the newest point kept: the trail period it falls in (from t = 0)."""
        age = np.linspace(1.0, 0.0, TRAIL_SAMPLES - 1)[:, None, None]  # oldest segment first
        colors = age * np.array(TRAIL_COLOR_OLD) + (1 - age) * np.array(TRAIL_COLOR_NEW)
        self.handle = scene.add_line_segments(
            "/aircraft_trail", np.zeros((TRAIL_SAMPLES - 1, 2, 3), np.float32),
            np.repeat(colors, 2, axis=1).astype(np.uint8), thickness=TRAIL_WIDTH_PX,
            thickness_units="screen",
        )  # fmt: skip

    def clear(self) -> None:
        self.count, self.last_slot = 0, -1

    def update(self, t_s: float, position_L) -> None:
        slot = math.floor(t_s / self.period_s + 1e-6)
        if slot <= self.last_slot:
            return
        self.last_slot = slot
        self.points_L[self.count % TRAIL_SAMPLES] = position_L
        self.count += 1
        self.handle.points = self.segments()

    def segments(self) -> np.ndarray:
        """The trail's segments in W, oldest first (TRAIL_SAMPLES - 1, 2, 3), float32."""
        n = min(self.count, TRAIL_SAMPLES)
        order = np.arange(self.count - n, self.count) % TRAIL_SAMPLES
        kept = self.points_L[order]
        path = np.empty((TRAIL_SAMPLES, 3))
        path[: TRAIL_SAMPLES - n] = kept[0]
        path[TRAIL_SAMPLES - n :] = kept
        path = self.anchor + self.scale * (path - kept[-1])
        return np.stack([path[:-1], path[1:]], axis=1).astype(np.float32)


def rotation(q_wxyz) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion [w, x, y, z]."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(q_wxyz, float))
    return out.reshape(3, 3)
