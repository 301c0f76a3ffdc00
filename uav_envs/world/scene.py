"""PyBullet bodies for the static solids of a floor plan: collision shapes, colours, floor texture.

Conversions follow :mod:`uav_envs.frames`: a solid at NED ``(x, y)`` between heights
``z_min`` and ``z_max`` becomes a body at PyBullet ``(x, -y, (z_min + z_max) / 2)``, and a box
heading ``yaw`` (north towards east) becomes a rotation by ``-yaw`` about PyBullet's ``z``.

Collision shapes. By default every solid is the static concave triangle mesh that the fast
caster also uses (:func:`uav_envs.world.mesh.solid_mesh`): a box exactly, a cylinder as its
prism. PyBullet's ray test against a triangle mesh is exact, so the reference and the fast
caster agree to float precision. ``box_shape="box"`` makes boxes ``GEOM_BOX`` primitives instead;
PyBullet ray-casts convex primitives iteratively (a subsimplex convex cast), and on about 2 % of
rays the hit then lies up to 1 mm off the face along its normal (measured; more along an
oblique ray), so that mode is for physics comparisons, not for checking lasers. The
floor's visual is a single textured quad on its top face, mapped so that the image of
:func:`uav_envs.maps.texture.floor_texture` lies on the floor as documented there (row ``i``
along NED ``x`` from ``x_min``, column ``j`` along NED ``y`` from ``y_min``).
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Literal

import cv2
import numpy as np

from uav_envs.frames import euler_to_bullet_quaternion, ned_to_bullet, quaternion_to_matrix
from uav_envs.maps.geometry import Box, Cylinder, Solid
from uav_envs.maps.plan import FloorPlan
from uav_envs.maps.texture import floor_extent, floor_texture
from uav_envs.world.mesh import prism_mesh, solid_mesh

#: Collision-filter group of the static map bodies.
STATIC_GROUP = 1
#: Collision-filter group of the moving boxes.
MOVING_GROUP = 2
#: Collision-filter group of vehicles (the laser's rays do not see them).
VEHICLE_GROUP = 4
#: Groups that lasers see.
RAY_MASK = STATIC_GROUP | MOVING_GROUP

#: Collision shape of box solids: exact triangle mesh or PyBullet's box primitive.
BoxShape = Literal["mesh", "box"]

#: RGBA colours of the solid kinds without a colour in the plan.
KIND_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "pillar": (0.62, 0.62, 0.66, 1.0),
    "obstacle": (0.55, 0.40, 0.25, 1.0),
    "floor": (0.5, 0.5, 0.5, 1.0),
    "ceiling": (0.92, 0.92, 0.92, 1.0),
}


def solid_colour(solid: Solid, plan: FloorPlan) -> tuple[float, float, float, float]:
    """RGBA of a solid: walls take ``plan.wall_color``, other kinds :data:`KIND_COLOURS`."""
    if solid.kind == "wall":
        r, g, b = plan.wall_color
        return (float(r), float(g), float(b), 1.0)
    return KIND_COLOURS[solid.kind]


def solid_pose(solid: Solid) -> tuple[list[float], list[float]]:
    """PyBullet base position [m] and quaternion of a solid's body."""
    height = 0.5 * (solid.z_min + solid.z_max)  # of the centre, up
    position = ned_to_bullet([float(solid.center[0]), float(solid.center[1]), -height])
    yaw = solid.yaw if isinstance(solid, Box) else 0.0
    return position.tolist(), euler_to_bullet_quaternion(0.0, 0.0, yaw).tolist()


def _local_mesh(solid: Solid) -> tuple[list[list[float]], list[int]]:
    """The solid's mesh in the body frame of :func:`solid_pose` (PyBullet axes)."""
    vertices, triangles = solid_mesh(solid)
    position, orientation = solid_pose(solid)
    world = ned_to_bullet(vertices)
    # Row vectors: (R^T (v - p))^T = (v - p)^T R.
    local = (world - np.asarray(position)) @ quaternion_to_matrix(orientation)
    return local.tolist(), triangles.ravel().astype(int).tolist()


def create_static_body(
    client: Any, solid: Solid, rgba: tuple[float, float, float, float], box_shape: BoxShape = "mesh"
) -> int:
    """Create the fixed body of one solid (collision shape and visual) and return its id.

    Args:
        client: A ``BulletClient``.
        solid: The primitive.
        rgba: Visual colour.
        box_shape: ``"mesh"``: exact triangle meshes (the prism of a cylinder, as the fast caster
            sees it); ``"box"``: PyBullet's primitives, ``GEOM_BOX`` and ``GEOM_CYLINDER`` (the
            true circle, up to the prism's sagitta from what the fast caster sees), which
            PyBullet frees with the world.
    """
    position, orientation = solid_pose(solid)
    height = solid.z_max - solid.z_min
    if isinstance(solid, Box):
        half = [0.5 * solid.length, 0.5 * solid.width, 0.5 * height]
        visual = client.createVisualShape(client.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
    elif isinstance(solid, Cylinder):
        visual = client.createVisualShape(
            client.GEOM_CYLINDER, radius=solid.radius, length=height, rgbaColor=list(rgba)
        )
    else:  # pragma: no cover - Solid is a closed union
        raise TypeError(f"unsupported solid {type(solid).__name__}")
    return _fixed_body(client, _collision_shape(client, solid, box_shape), visual, position, orientation)


def _collision_shape(client: Any, solid: Solid, box_shape: BoxShape) -> int:
    """The collision shape of a static solid (see :func:`create_static_body` for ``box_shape``)."""
    height = solid.z_max - solid.z_min
    if box_shape == "box" and isinstance(solid, Box):
        half = [0.5 * solid.length, 0.5 * solid.width, 0.5 * height]
        return int(client.createCollisionShape(client.GEOM_BOX, halfExtents=half))
    if box_shape == "box" and isinstance(solid, Cylinder):
        return int(client.createCollisionShape(client.GEOM_CYLINDER, radius=solid.radius, height=height))
    if box_shape not in ("box", "mesh"):
        raise ValueError(f"box_shape must be 'mesh' or 'box', got {box_shape!r}")
    vertices, indices = _local_mesh(solid)
    return int(
        client.createCollisionShape(
            client.GEOM_MESH, vertices=vertices, indices=indices, flags=client.GEOM_FORCE_CONCAVE_TRIMESH
        )
    )


def _fixed_body(
    client: Any, collision: int, visual: int, position: list[float], orientation: list[float]
) -> int:
    """A massless (fixed) body in the static collision group."""
    body = client.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=visual,
        basePosition=position,
        baseOrientation=orientation,
    )
    client.setCollisionFilterGroupMask(body, -1, STATIC_GROUP, -1)
    return int(body)


def box_collision_shape(client: Any, half_extents: list[float], box_shape: BoxShape = "mesh") -> int:
    """Collision shape of a box centred on its body frame (the moving boxes).

    Args:
        client: A ``BulletClient``.
        half_extents: Half sizes along the body axes [m].
        box_shape: ``"mesh"`` (12-triangle mesh, exact ray tests) or ``"box"`` (``GEOM_BOX``).
    """
    if box_shape == "box":
        return int(client.createCollisionShape(client.GEOM_BOX, halfExtents=list(half_extents)))
    hx, hy, hz = half_extents
    vertices, triangles = prism_mesh(np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]), -hz, hz)
    return int(
        client.createCollisionShape(
            client.GEOM_MESH,
            vertices=vertices.tolist(),
            indices=triangles.ravel().astype(int).tolist(),
            flags=client.GEOM_FORCE_CONCAVE_TRIMESH,
        )
    )


def create_floor_body(
    client: Any, solid: Box, plan: FloorPlan, box_shape: BoxShape = "mesh", textured: bool = True
) -> tuple[int, int]:
    """Create the floor slab with a textured top face.

    The texture is written to a temporary PNG for ``loadTexture`` and the file is removed
    straight after. Without a camera nothing sees it, and drawing it is most of the cost of
    building a world, so ``textured=False`` leaves the floor plain grey.

    Args:
        client: A ``BulletClient``.
        solid: The plan's floor box (kind ``"floor"``).
        plan: The plan, for :func:`~uav_envs.maps.texture.floor_texture`.
        box_shape: Collision shape kind, as for :func:`create_static_body`.
        textured: Put the floor texture on the top face.

    Returns:
        ``(body id, texture id)``; the texture id is ``-1`` for an untextured floor.
    """
    position, orientation = solid_pose(solid)
    height = solid.z_max - solid.z_min
    collision = _collision_shape(client, solid, box_shape)
    if not textured:
        half = [0.5 * solid.length, 0.5 * solid.width, 0.5 * height]
        visual = client.createVisualShape(client.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.6, 0.6, 1.0])
        return _fixed_body(client, collision, visual, position, orientation), -1
    x0, x1, y0, y1 = floor_extent(plan)
    top = 0.5 * height
    # The quad's corners in the body frame (PyBullet axes, y = -y_ned), and the texture
    # coordinates of the same NED points: u runs along image columns (NED y); v runs up the
    # image from its last row (OpenGL convention), so row 0 (v = 1) lies at x_min.
    cx, cy = position[0], position[1]
    corners_ned = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    quad = [[x - cx, -y - cy, top] for x, y in corners_ned]
    uvs = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    # The quad's triangles run counter-clockwise seen from above (z up): the face points up.
    visual = client.createVisualShape(
        client.GEOM_MESH,
        vertices=quad,
        indices=[0, 2, 1, 0, 3, 2],
        uvs=uvs,
        normals=[[0.0, 0.0, 1.0]] * 4,
        rgbaColor=[1.0, 1.0, 1.0, 1.0],
    )
    body = _fixed_body(client, collision, visual, position, orientation)
    image = floor_texture(plan)
    fd, path = tempfile.mkstemp(suffix=".png", prefix="uav_envs_floor_")
    try:
        os.close(fd)
        if not cv2.imwrite(path, cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)):
            raise OSError(f"could not write the floor texture to {path}")
        texture = int(client.loadTexture(path))
    finally:
        os.remove(path)
    client.changeVisualShape(body, -1, textureUniqueId=texture)
    return int(body), texture
