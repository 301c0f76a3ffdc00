"""Synthetic laser scans of known geometry for the ICP tests: rays cast against line segments in numpy."""

from __future__ import annotations

import math

import numpy as np


def box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float, float, float]]:
    """The four walls of an axis-aligned rectangle as segments ``(ax, ay, bx, by)`` [m]."""
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


#: An 8 x 6 m room with an off-centre pillar and a slanted cabinet (no symmetry) [m].
ROOM = [*box(-3.0, -2.5, 5.0, 3.5), *box(1.5, 0.8, 2.1, 1.4), (-2.0, -1.0, -1.2, -2.2)]
#: Two parallel walls 3 m apart, far longer than the sensor range [m].
CORRIDOR = [(-60.0, -1.5, 60.0, -1.5), (-60.0, 1.5, 60.0, 1.5)]


def cast(
    segments: list[tuple[float, float, float, float]],
    pose: tuple[float, float, float],
    beams: int = 1081,
    field_of_view: float = math.radians(270.0),
    max_range: float = 30.0,
    noise: float = 0.0,
    seed: int = 0,
    angles: np.ndarray | None = None,
) -> np.ndarray:
    """Valid returns of a scan from ``pose`` ``(x, y, theta)`` as points in the sensor frame, ``(k, 2)``.

    The beams span ``field_of_view`` evenly, ends included, unless ``angles`` [rad] are given.
    """
    if angles is None:
        angles = -field_of_view / 2 + np.arange(beams) * field_of_view / (beams - 1)
    x, y, th = pose
    d = np.stack([np.cos(angles + th), np.sin(angles + th)], axis=1)  # (n, 2)
    seg = np.asarray(segments, dtype=np.float64)
    a, e = seg[:, :2], seg[:, 2:] - seg[:, :2]  # (m, 2)
    # Solve o + s d = a + u e for every ray and segment (Cramer's rule).
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    ao = a[None, :, :] - np.array([x, y])
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (ao[..., 0] * e[None, :, 1] - ao[..., 1] * e[None, :, 0]) / denom
        u = (ao[..., 0] * d[:, None, 1] - ao[..., 1] * d[:, None, 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (s > 0) & (u >= 0) & (u <= 1)
    r = np.where(hit, s, np.inf).min(axis=1)
    if noise > 0:
        r = r + np.random.default_rng(seed).normal(0.0, noise, size=r.shape)
    ok = r < max_range
    return np.column_stack([r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])])


def step(pose: tuple[float, float, float], inc: tuple[float, float, float]) -> tuple[float, float, float]:
    """Pose ``pose`` moved by the increment ``inc`` expressed in its own frame."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return (x + c * inc[0] - s * inc[1], y + s * inc[0] + c * inc[1], th + inc[2])
