"""Exact triangle meshes of the floor-plan solids, in NED coordinates.

Both the PyBullet bodies (for cylinders) and the Embree scene are built from these meshes, so
the physics, the reference ray test and the fast ray caster see the same surfaces. A
:class:`~uav_envs.maps.Box` is triangulated exactly (8 vertices, 12 triangles); a
:class:`~uav_envs.maps.Cylinder` becomes the ``CYLINDER_SIDES``-gon prism inscribed in it
(chord error below 1 mm for radii up to 1.8 m, see :mod:`uav_envs.maps.geometry`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from uav_envs.frames import FloatArray
from uav_envs.maps.geometry import CYLINDER_SIDES, Box, Cylinder, Solid

IntArray = NDArray[np.int64]


def prism_mesh(footprint: FloatArray, z_min: float, z_max: float) -> tuple[FloatArray, IntArray]:
    """Triangle mesh of an upright prism over a convex footprint.

    Args:
        footprint: Convex polygon ``(x, y)`` NED [m], counter-clockwise in ``(x, y)``, shape ``(k, 2)``.
        z_min: Height of the bottom face above the floor [m].
        z_max: Height of the top face above the floor [m].

    Returns:
        ``vertices`` NED [m] of shape ``(2 k, 3)`` (bottom ring then top ring; NED ``z = -height``)
        and ``triangles`` of shape ``(4 k - 4, 3)`` (indices into ``vertices``): ``2 k`` side
        triangles and two fans of ``k - 2`` for the caps.
    """
    fp = np.asarray(footprint, dtype=np.float64)
    k = len(fp)
    bottom = np.column_stack([fp, np.full(k, -z_min)])
    top = np.column_stack([fp, np.full(k, -z_max)])
    vertices = np.vstack([bottom, top])
    i = np.arange(k)
    j = (i + 1) % k
    sides = np.vstack([np.column_stack([i, j, k + j]), np.column_stack([i, k + j, k + i])])
    f = np.arange(1, k - 1)
    bottom_cap = np.column_stack([np.zeros(k - 2, dtype=np.int64), f + 1, f])
    top_cap = np.column_stack([np.full(k - 2, k), k + f, k + f + 1])
    return vertices, np.vstack([sides, bottom_cap, top_cap]).astype(np.int64)


def solid_mesh(solid: Solid, sides: int = CYLINDER_SIDES) -> tuple[FloatArray, IntArray]:
    """Triangle mesh of one solid, NED [m].

    Args:
        solid: A box or a cylinder of a floor plan.
        sides: Number of sides of the prism standing for a cylinder.

    Returns:
        ``(vertices (v, 3), triangles (t, 3))``; see :func:`prism_mesh`.
    """
    if isinstance(solid, Box):
        return prism_mesh(solid.footprint(), solid.z_min, solid.z_max)
    if isinstance(solid, Cylinder):
        return prism_mesh(solid.footprint(sides), solid.z_min, solid.z_max)
    raise TypeError(f"cannot mesh {type(solid).__name__}; expected Box or Cylinder")


def scene_mesh(solids: Sequence[Solid], sides: int = CYLINDER_SIDES) -> tuple[FloatArray, IntArray, IntArray]:
    """One triangle soup of all solids.

    Args:
        solids: The primitives (``FloorPlan.solids``).
        sides: Number of sides of a cylinder's prism.

    Returns:
        ``vertices`` NED [m] ``(v, 3)``, ``triangles`` ``(t, 3)`` and ``owner`` ``(t,)``: the index
        in ``solids`` of the solid each triangle belongs to.
    """
    verts: list[FloatArray] = []
    tris: list[IntArray] = []
    owner: list[IntArray] = []
    base = 0
    for index, solid in enumerate(solids):
        v, t = solid_mesh(solid, sides)
        verts.append(v)
        tris.append(t + base)
        owner.append(np.full(len(t), index, dtype=np.int64))
        base += len(v)
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.vstack(verts), np.vstack(tris), np.concatenate(owner)
