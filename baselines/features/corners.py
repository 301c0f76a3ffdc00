"""Corner features: intersections of two line features, eqs. (8.25)-(8.27) (thesis section 8.3.2).

A corner is where two lines ``x cos(alpha_i) + y sin(alpha_i) = r_i`` (``i = 1, 2``) meet,
``A p = (r_1, r_2)`` with ``A = [[cos alpha_1, sin alpha_1], [cos alpha_2, sin alpha_2]]``.
It is kept only if the lines cross at an angle of at least ``min_angle`` and each line has a
piece ending within ``max_distance`` of the intersection, so that it is a corner of the scene
and not the virtual meeting point of two walls far beyond what was seen.

Covariance (the derivation the thesis leaves to its ref. [57]): differentiating ``A p = r``,
``dp/dr_i = A^-1 e_i`` and ``dp/dalpha_i = -A^-1 e_i t_i`` with
``t_i = -x sin(alpha_i) + y cos(alpha_i)`` the corner's coordinate along line ``i``, so

    J = A^-1 [[-t_1, 1, 0, 0], [0, 0, -t_2, 1]]       (Jacobian of p in (alpha_1, r_1, alpha_2, r_2))
    Sigma_p = J diag(Sigma_1, Sigma_2) J^T

for two lines fitted from disjoint returns (independent). The corner's angle (the ``alpha`` of
(8.26)) is the opening between the two walls, seen from the corner towards the returns of each,
and its direction (the ``beta``) is that of the bisector; both depend on ``alpha_1`` and
``alpha_2`` only, with ``d angle = s (d alpha_2 - d alpha_1)`` (``s`` the sign of the turn from
wall 1 to wall 2) and ``d direction = (d alpha_1 + d alpha_2) / 2``, which completes the 4 x 4
covariance (8.27).

A corner is concave when the scanner lies inside the wedge of the two walls (a room's corner
seen from inside), convex otherwise (a pillar's or a box's corner).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.features import kernels
from baselines.features.lines import FloatArray, LineSegment


@dataclass(frozen=True)
class Corner:
    """A corner feature, eqs. (8.25)-(8.27).

    Attributes:
        position: ``(x, y)`` in the scan's frame [m], shape ``(2,)``.
        covariance: Covariance of ``position`` [m^2], shape ``(2, 2)``.
        angle: Opening angle between the two walls, in ``(0, pi)`` [rad] (``alpha`` of (8.26)).
        direction: Direction of the bisector of the two walls, from the corner [rad]
            (``beta`` of (8.26)).
        full_covariance: Covariance of ``(x, y, angle, direction)``, shape ``(4, 4)`` (8.27).
        lines: Indices of the two lines in the list given to :func:`extract_corners`.
        convex: ``True`` for a corner sticking out towards the scanner (a pillar's), ``False``
            for an inside corner (two room walls).
    """

    position: FloatArray
    covariance: FloatArray
    angle: float
    direction: float
    full_covariance: FloatArray
    lines: tuple[int, int]
    convex: bool


@dataclass(frozen=True)
class CornerConfig:
    """Settings of :func:`extract_corners`.

    Attributes:
        min_angle: Smallest angle between the two lines [rad] (the acute one, in ``(0, pi/2]``).
        max_distance: Largest distance from the intersection to the nearest end of a piece of
            each line [m].
    """

    min_angle: float = math.radians(30.0)
    max_distance: float = 0.3

    def __post_init__(self) -> None:
        if not (0.0 < self.min_angle <= math.pi / 2):
            raise ValueError(f"CornerConfig: min_angle must be in (0, pi/2] rad, got {self.min_angle}")
        if not self.max_distance >= 0.0:
            raise ValueError(f"CornerConfig: max_distance must be >= 0 m, got {self.max_distance}")


def _intersect(
    params_1: ArrayLike,
    cov_1: ArrayLike,
    params_2: ArrayLike,
    cov_2: ArrayLike,
    with_covariance: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Intersection of two polar lines and its covariance (see the module docstring).

    Args:
        params_1: ``(alpha, r)`` of line 1 [rad, m], shape ``(..., 2)``.
        cov_1: Its covariance, shape ``(..., 2, 2)``.
        params_2: As ``params_1`` for line 2 (not parallel to line 1).
        cov_2: As ``cov_1`` for line 2.
        with_covariance: Compute the covariance (else it is returned empty).

    Returns:
        ``(position, covariance, jacobian)``: shapes ``(..., 2)`` [m], ``(..., 2, 2)`` [m^2]
        and ``(..., 2, 4)``.
    """
    p1 = np.asarray(params_1, dtype=np.float64)
    p2 = np.asarray(params_2, dtype=np.float64)
    c1, s1 = np.cos(p1[..., 0]), np.sin(p1[..., 0])
    c2, s2 = np.cos(p2[..., 0]), np.sin(p2[..., 0])
    det = c1 * s2 - s1 * c2  # sin(alpha_2 - alpha_1)
    # A^-1 = [[s2, -s1], [-c2, c1]] / det
    inv = np.stack([np.stack([s2, -s1], -1), np.stack([-c2, c1], -1)], -2) / det[..., None, None]
    r = np.stack([p1[..., 1], p2[..., 1]], -1)
    pos = np.einsum("...ij,...j->...i", inv, r)
    t1 = -pos[..., 0] * s1 + pos[..., 1] * c1
    t2 = -pos[..., 0] * s2 + pos[..., 1] * c2
    # J = A^-1 [[-t1, 1, 0, 0], [0, 0, -t2, 1]]; columns (alpha_1, r_1, alpha_2, r_2).
    j = np.concatenate(
        [
            -inv[..., :, :1] * t1[..., None, None],
            inv[..., :, :1],
            -inv[..., :, 1:] * t2[..., None, None],
            inv[..., :, 1:],
        ],
        axis=-1,
    )
    if not with_covariance:
        return pos, np.empty((0, 2, 2)), j
    block = np.zeros((*pos.shape[:-1], 4, 4))
    block[..., :2, :2] = np.asarray(cov_1, dtype=np.float64)
    block[..., 2:, 2:] = np.asarray(cov_2, dtype=np.float64)
    cov = j @ block @ np.swapaxes(j, -1, -2)
    return pos, cov, j


def intersect_lines(
    params_1: ArrayLike, cov_1: ArrayLike, params_2: ArrayLike, cov_2: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Intersection of two polar lines and its covariance (see the module docstring).

    Args:
        params_1: ``(alpha, r)`` of line 1 [rad, m], shape ``(..., 2)``.
        cov_1: Its covariance, shape ``(..., 2, 2)``.
        params_2: As ``params_1`` for line 2 (not parallel to line 1).
        cov_2: As ``cov_1`` for line 2.

    Returns:
        ``(position, covariance)``: shapes ``(..., 2)`` [m] and ``(..., 2, 2)`` [m^2].
    """
    pos, cov, _ = _intersect(params_1, cov_1, params_2, cov_2)
    return pos, cov


def extract_corners(lines: Sequence[LineSegment], config: CornerConfig | None = None) -> list[Corner]:
    """Corners of a scan's lines (section 8.3.2, "corner extraction").

    Args:
        lines: Line features of one scan (from :func:`baselines.features.lines.extract_lines`).
        config: Settings (default :class:`CornerConfig`).

    Returns:
        The corners, ordered by their line indices.
    """
    cfg = config if config is not None else CornerConfig()
    m = len(lines)
    if m < 2:
        return []
    params = np.array([(ln.alpha, ln.r) for ln in lines])
    covs = np.array([ln.covariance for ln in lines])
    pieces = np.concatenate([ln.pieces for ln in lines])  # (K, 2): two rows per piece
    piece_off = np.zeros(m + 1, dtype=np.int64)
    np.cumsum([len(ln.pieces) for ln in lines], out=piece_off[1:])
    return _corners_of(params[:, 0].copy(), params[:, 1].copy(), covs, pieces, piece_off, cfg)


def _corners_of(
    alpha: FloatArray,
    r: FloatArray,
    cov: FloatArray,
    pieces: FloatArray,
    piece_off: NDArray[np.int64],
    cfg: CornerConfig,
) -> list[Corner]:
    """:func:`extract_corners` of lines given as arrays.

    Args:
        alpha, r: The lines' ``(alpha, r)`` [rad, m], shapes ``(m,)``.
        cov: Their covariances, shape ``(m, 2, 2)``.
        pieces: Their pieces' end points [m], shape ``(K, 2)``; line ``k``'s are
            ``pieces[piece_off[k]:piece_off[k + 1]]``, two rows a piece.
        piece_off: Shape ``(m + 1,)``.
        cfg: Settings.
    """
    # One dtype and layout per argument, so that the kernel is compiled (and cached) only once.
    f64, i64 = np.float64, np.int64
    pairs, position, angle, direction, full, convex = kernels.corners(
        np.ascontiguousarray(alpha, f64), np.ascontiguousarray(r, f64),
        np.ascontiguousarray(cov, f64), np.ascontiguousarray(pieces, f64),
        np.ascontiguousarray(piece_off, i64), math.sin(cfg.min_angle), float(cfg.max_distance),
    )  # fmt: skip
    pair_list, angles, directions = pairs.tolist(), angle.tolist(), direction.tolist()
    convexity = convex.tolist()
    return [
        Corner(
            position=position[k],
            covariance=full[k, :2, :2].copy(),
            angle=angles[k],
            direction=directions[k],
            full_covariance=full[k],
            lines=(pair_list[k][0], pair_list[k][1]),
            convex=convexity[k],
        )
        for k in range(len(angles))
    ]
