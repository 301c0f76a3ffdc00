"""Ray casting against the world: a fast Embree caster and PyBullet's ``rayTestBatch`` reference.

Both casters implement one interface, :meth:`RayCaster.cast`::

    distances = caster.cast(origins, directions, max_range)

with ``origins`` NED [m] of shape ``(n, 3)`` or ``(3,)`` (one origin for all rays, as for a
scanning laser), ``directions`` unit NED vectors of shape ``(n, 3)`` and ``max_range`` [m]. The
result has shape ``(n,)``, float64: the distance along each ray to the first surface, ``inf``
where nothing is hit within ``max_range``. Surfaces are seen from both sides; a ray that starts
inside a moving box reports 0.

:class:`EmbreeCaster` intersects the exact triangle meshes of the static solids
(:mod:`uav_envs.world.mesh`) with Embree (``embreex``, single precision, so distances carry an
error of a few micrometres at tens of metres) and the moving boxes of :class:`MovingBoxes`
analytically in numpy, and takes the nearer hit. Single precision resolves a coordinate ``x`` to
about ``6e-8 |x|`` only, so a plan far from the origin (a georeferenced building, 1e7 m out) is
cast in a local frame: when any vertex lies more than :data:`LOCAL_FRAME_THRESHOLD` from the
origin, the vertices and the ray origins are moved (in float64) by the centre of the solids'
bounding box before they are rounded to float32; the ranges of a plan translated by any distance
(tested to 1e9 m) then agree with those at the origin within 1 mm. Plans near the origin keep the
world frame (and their ranges to the bit). Solids that span more than :data:`MAX_LOCAL_EXTENT`
from their centre, where float32 steps exceed 1 mm, are refused at construction with
:class:`FarCoordinatesError`.

:class:`BulletCaster` asks PyBullet, which holds the same geometry as rigid bodies; the two agree
within 1 mm (``tests/world``).
"""

from __future__ import annotations

import hashlib
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from embreex import mesh_construction, rtcore_scene
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray, ned_to_bullet
from uav_envs.maps.geometry import CYLINDER_SIDES, Solid
from uav_envs.world.mesh import scene_mesh

#: Ray length used by the PyBullet reference when ``max_range`` is infinite [m].
BULLET_INFINITE_RANGE = 1000.0
#: PyBullet's largest ``rayTestBatch`` (``MAX_RAY_INTERSECTION_BATCH_SIZE``).
_BULLET_BATCH = 16384
#: Embree reports a miss by leaving ``tfar`` at this value.
_EMBREE_MISS = 1e37
#: Largest vertex coordinate [m] that :class:`EmbreeCaster` casts in the world frame itself
#: (float32 steps there are 6e-5 m); beyond it, it casts in a frame centred on the solids.
LOCAL_FRAME_THRESHOLD = 1024.0
#: Largest distance [m] of a vertex from the centre of the solids' bounding box that
#: :class:`EmbreeCaster` accepts: float32 steps are 0.98 mm below 2**14 m and 1.95 mm above.
MAX_LOCAL_EXTENT = 2.0**14


class FarCoordinatesError(ValueError):
    """The static solids span more than the single-precision caster resolves to 1 mm."""


def local_frame_origin(vertices: ArrayLike) -> FloatArray:
    """Origin of the frame :class:`EmbreeCaster` casts in, NED [m], shape ``(3,)``.

    Zero when every vertex lies within :data:`LOCAL_FRAME_THRESHOLD` of the origin (the world
    frame), else the centre of the vertices' bounding box.

    Args:
        vertices: NED vertices [m], shape ``(n, 3)``.

    Raises:
        FarCoordinatesError: For a non-finite vertex, or for vertices more than
            :data:`MAX_LOCAL_EXTENT` from that centre.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        return np.zeros(3)
    if not np.all(np.isfinite(v)):
        raise FarCoordinatesError("the solids have a non-finite vertex coordinate")
    lo, hi = v.min(axis=0), v.max(axis=0)
    if max(float(np.abs(lo).max()), float(np.abs(hi).max())) <= LOCAL_FRAME_THRESHOLD:
        return np.zeros(3)
    centre = 0.5 * (lo + hi)
    reach = float(np.abs(v - centre).max())
    if reach > MAX_LOCAL_EXTENT:
        raise FarCoordinatesError(
            f"the solids reach {reach:.6g} m from their centre {centre.tolist()}; the float32 ray "
            f"caster resolves 1 mm only within {MAX_LOCAL_EXTENT:g} m of it: split the plan"
        )
    return centre


class RayCaster(ABC):
    """Interface of the ray casters (see the module docstring for the conventions)."""

    #: Short name, used to pick a caster (``"embree"``, ``"pybullet"``).
    name: str = ""

    @abstractmethod
    def cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float = math.inf) -> FloatArray:
        """Distance to the first hit along each ray.

        Args:
            origins: Ray origins NED [m], shape ``(n, 3)``, or ``(3,)`` shared by all rays.
            directions: Unit directions NED, shape ``(n, 3)``.
            max_range: Hits further than this are ignored [m].

        Returns:
            Distances [m], shape ``(n,)``, ``inf`` for no hit within ``max_range``.
        """


def _rays(origins: ArrayLike, directions: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate and broadcast ray arrays to ``(n, 3)`` float64 each."""
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape (n, 3), got {d.shape}")
    o = np.asarray(origins, dtype=np.float64)
    if o.shape == (3,):
        o = np.broadcast_to(o, d.shape)
    elif o.shape != d.shape:
        raise ValueError(f"origins must have shape (3,) or {d.shape}, got {o.shape}")
    return o, d


class MovingBoxes:
    """Oriented boxes whose poses change at run time, intersected analytically (slab method).

    Poses are NED: a box's centre ``c`` [m] and body-to-NED rotation ``R``; a point ``p`` lies
    in the box when ``|R^T (p - c)| <= h`` component-wise, with ``h`` the half extents [m].
    """

    def __init__(self) -> None:
        self.names: list[str] = []
        self._half = np.zeros((0, 3))
        self._centre = np.zeros((0, 3))
        self._rot = np.zeros((0, 3, 3))

    def __len__(self) -> int:
        return len(self.names)

    def add(self, name: str, half_extents: ArrayLike, centre: ArrayLike, rotation: ArrayLike) -> int:
        """Add a box and return its index.

        Args:
            name: Unique name.
            half_extents: Half sizes along the box axes [m], shape ``(3,)``.
            centre: NED centre [m], shape ``(3,)``.
            rotation: Box-to-NED rotation, shape ``(3, 3)``.
        """
        if name in self.names:
            raise ValueError(f"a moving box named {name!r} already exists")
        h = np.asarray(half_extents, dtype=np.float64).reshape(1, 3)
        if not np.all(h > 0.0):
            raise ValueError(f"half extents must be positive, got {h.ravel().tolist()}")
        self.names.append(name)
        self._half = np.vstack([self._half, h])
        self._centre = np.vstack([self._centre, np.asarray(centre, dtype=np.float64).reshape(1, 3)])
        self._rot = np.concatenate([self._rot, np.asarray(rotation, dtype=np.float64).reshape(1, 3, 3)])
        return len(self.names) - 1

    def remove(self, name: str) -> None:
        """Remove a box by name."""
        i = self.names.index(name)
        self.names.pop(i)
        self._half = np.delete(self._half, i, axis=0)
        self._centre = np.delete(self._centre, i, axis=0)
        self._rot = np.delete(self._rot, i, axis=0)

    def set_pose(self, name: str, centre: ArrayLike, rotation: ArrayLike) -> None:
        """Move a box: NED centre [m] ``(3,)`` and box-to-NED rotation ``(3, 3)``."""
        i = self.names.index(name)
        self._centre[i] = np.asarray(centre, dtype=np.float64)
        self._rot[i] = np.asarray(rotation, dtype=np.float64)

    def pose(self, name: str) -> tuple[FloatArray, FloatArray]:
        """NED centre [m] and box-to-NED rotation of a box (copies)."""
        i = self.names.index(name)
        return self._centre[i].copy(), self._rot[i].copy()

    def half_extents(self, name: str) -> FloatArray:
        """Half sizes [m], shape ``(3,)``."""
        return self._half[self.names.index(name)].copy()

    def cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float = math.inf) -> FloatArray:
        """Nearest hit of each ray on any box; see :meth:`RayCaster.cast`."""
        o, d = _rays(origins, directions)
        out = np.full(len(d), np.inf)
        if not self.names:
            return out
        # Rays in each box frame: o' = R^T (o - c), d' = R^T d; shapes (m, n, 3).
        ob = np.einsum("mji,mnj->mni", self._rot, o[None, :, :] - self._centre[:, None, :])
        db = np.einsum("mji,nj->mni", self._rot, d)
        h = self._half[:, None, :]
        parallel = db == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / db
            t1 = np.where(parallel, -np.inf, (-h - ob) * inv)
            t2 = np.where(parallel, np.inf, (h - ob) * inv)
        t_near = np.minimum(t1, t2).max(axis=2)
        t_far = np.maximum(t1, t2).min(axis=2)
        # A ray parallel to a slab and outside it never enters the box.
        outside = np.any(parallel & (np.abs(ob) > h), axis=2)
        hit = (t_near <= t_far) & (t_far >= 0.0) & ~outside
        dist = np.where(hit, np.maximum(t_near, 0.0), np.inf).min(axis=0)
        out = np.where(dist <= max_range, dist, np.inf)
        return out


#: Ray counts (and ranges) whose buffers :class:`EmbreeCaster` keeps at a time.
_MAX_BUFFER_SETS = 8


@dataclass(frozen=True)
class _Buffers:
    """Float32 work arrays of :class:`EmbreeCaster` for one ray count ``n``."""

    origins: NDArray[np.float32]  # (n, 3)
    shared_origin: NDArray[np.float32]  # (n, 3) view of one row, stride 0
    directions: NDArray[np.float32]  # (n, 3), row-major
    directions_f: NDArray[np.float32]  # (n, 3), column-major
    lengths: NDArray[np.float32]  # (n,)


class EmbreeCaster(RayCaster):
    """Fast exact caster: Embree over the static meshes plus analytic moving boxes.

    Args:
        solids: The static primitives (``FloorPlan.solids``).
        moving: Moving boxes to intersect as well (shared with the world, so that pose
            changes are seen at once), or ``None``.
        sides: Number of sides of a cylinder's prism.

    Attributes:
        frame_origin: Origin of the local frame the static meshes are cast in, NED [m], shape
            ``(3,)``; zero for plans near the world origin (:func:`local_frame_origin`).

    Raises:
        FarCoordinatesError: If the solids span more than :data:`MAX_LOCAL_EXTENT`.
    """

    name = "embree"

    def __init__(
        self, solids: Sequence[Solid], moving: MovingBoxes | None = None, sides: int = CYLINDER_SIDES
    ) -> None:
        vertices, triangles, owner = scene_mesh(solids, sides)
        self.owner = owner
        self.frame_origin = local_frame_origin(vertices)
        # Only a far plan is moved: near the origin the float32 vertices stay those of the world frame.
        self._local = bool(np.any(self.frame_origin))
        if self._local:
            vertices = vertices - self.frame_origin
        # Robust mode makes the ray-triangle test watertight at shared edges.
        self._scene = rtcore_scene.EmbreeScene(robust=True)
        self._empty = len(triangles) == 0
        vertices32, triangles32 = vertices.astype(np.float32), triangles.astype(np.int32)
        if not self._empty:
            mesh_construction.TriangleMesh(self._scene, vertices32, triangles32)
        #: A digest of the static scene (the float32 mesh and the frame origin): casters with the
        #: same key answer every ray alike, so one of them can cast the rays of all.
        self.scene_key: bytes = hashlib.sha256(
            vertices32.tobytes() + triangles32.tobytes() + self.frame_origin.tobytes()
        ).digest()
        self.moving = moving
        # Preallocated float32 buffers per ray count (a vehicle may carry lasers of different
        # sizes): origins, a shared-origin view, directions in both layouts, and the ray lengths
        # that Embree overwrites with the hit distances. A shared origin (a scan) is one row
        # seen n times through a zero stride: three stores instead of an (n, 3) copy.
        self._origin = np.zeros(3, dtype=np.float32)
        self._bufs: dict[int, _Buffers] = {}
        self._lengths: dict[float, np.float32] = {}

    def _buffers(self, n: int) -> _Buffers:
        bufs = self._bufs.get(n)
        if bufs is None:
            if len(self._bufs) >= _MAX_BUFFER_SETS:
                self._bufs.clear()
            shared = np.lib.stride_tricks.as_strided(
                self._origin, shape=(n, 3), strides=(0, self._origin.strides[0]), writeable=True
            )
            bufs = _Buffers(
                origins=np.zeros((n, 3), dtype=np.float32),
                shared_origin=shared,
                directions=np.zeros((n, 3), dtype=np.float32),
                directions_f=np.zeros((n, 3), dtype=np.float32, order="F"),
                lengths=np.zeros(n, dtype=np.float32),
            )
            self._bufs[n] = bufs
        return bufs

    @staticmethod
    def _ray_length(max_range: float) -> np.float32:
        """The float32 ray length given to Embree: the smallest float32 above ``max_range``.

        Embree then skips everything beyond the range (a 4 m scan in a 30 m hall costs half
        as much), and a miss returns this length unchanged, which is above ``max_range``.
        """
        if not max_range < 0.5 * _EMBREE_MISS:
            return np.float32(_EMBREE_MISS)
        length = np.float32(max_range)
        while float(length) <= max_range:
            length = np.nextafter(length, np.float32(np.inf))
        return length

    def cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float = math.inf) -> FloatArray:
        """See :meth:`RayCaster.cast`."""
        d = np.asarray(directions)
        o = np.asarray(origins)
        if d.ndim != 2 or d.shape[1] != 3 or (o.shape != (3,) and o.shape != d.shape):
            o, d = _rays(o, d)  # raises with a clear message
        if math.isnan(max_range) or max_range < 0.0:
            raise ValueError(f"max_range must be >= 0, got {max_range}")
        n = len(d)
        bufs = self._buffers(n)
        # Far plans: the origins enter the local frame in float64, before the float32 rounding.
        o_local = o - self.frame_origin if self._local else o
        if o.shape == (3,):
            self._origin[...] = o_local
            o32 = bufs.shared_origin
        else:
            o32 = bufs.origins
            o32[...] = o_local
        # Column-major directions (a scan's R @ D transposed) keep their layout: a plain copy
        # instead of a transposing one; Embree reads them through their strides.
        d32 = bufs.directions_f if d.flags.f_contiguous and not d.flags.c_contiguous else bufs.directions
        d32[...] = d
        if self._empty:
            dist = np.full(n, np.inf)
        else:
            length = self._lengths.get(max_range)
            if length is None:
                if len(self._lengths) >= _MAX_BUFFER_SETS:
                    self._lengths.clear()
                length = self._lengths[max_range] = self._ray_length(max_range)
            bufs.lengths.fill(length)
            # DISTANCE query: Embree writes each hit's distance over the ray length.
            dist = self._scene.run(o32, d32, dists=bufs.lengths, query="DISTANCE").astype(np.float64)
        if self.moving is not None and len(self.moving):
            np.minimum(dist, self.moving.cast(o, d), out=dist)
        dist[dist > min(max_range, 0.5 * _EMBREE_MISS)] = np.inf
        return dist


class BulletCaster(RayCaster):
    """Reference caster: PyBullet's ``rayTestBatch`` on the world's bodies.

    Args:
        client: The world's ``BulletClient``.
        collision_mask: Collision-filter mask of the rays (bodies whose group has no bit in
            common with it, such as the vehicle, are not seen).
        num_threads: ``numThreads`` of ``rayTestBatch`` (1: single-threaded, 0: all cores).
    """

    name = "pybullet"

    def __init__(self, client: Any, collision_mask: int = -1, num_threads: int = 1) -> None:
        self.client = client
        self.collision_mask = int(collision_mask)
        self.num_threads = int(num_threads)

    def cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float = math.inf) -> FloatArray:
        """See :meth:`RayCaster.cast`."""
        o, d = _rays(origins, directions)
        length = max_range if math.isfinite(max_range) else BULLET_INFINITE_RANGE
        start = ned_to_bullet(o)
        end = ned_to_bullet(o + length * d)
        out = np.full(len(d), np.inf)
        for k in range(0, len(d), _BULLET_BATCH):
            sl = slice(k, k + _BULLET_BATCH)
            hits = self.client.rayTestBatch(
                start[sl].tolist(),
                end[sl].tolist(),
                numThreads=self.num_threads,
                collisionFilterMask=self.collision_mask,
            )
            frac = np.array([h[2] if h[0] >= 0 else np.inf for h in hits])
            out[sl] = frac * length
        out[out > max_range] = np.inf
        return out
