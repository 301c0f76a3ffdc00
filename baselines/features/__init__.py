"""Laser line and corner features (thesis section 8.3.2, eqs. (8.22)-(8.27); section 9.2.1).

>>> import numpy as np
>>> from baselines.features import extract_features
>>> angles = np.linspace(-1.0, 1.0, 201)
>>> ranges = 2.0 / np.cos(angles)          # a wall 2 m ahead, seen from its normal
>>> lines, corners = extract_features(ranges, angles, 0.01)
>>> len(lines), round(lines[0].r, 6), round(lines[0].alpha, 6), corners
(1, 2.0, 0.0, [])

- :mod:`~baselines.features.lines`: split-and-merge clustering, the maximum-likelihood line fit
  with its covariance, merging and filtering; :class:`LineSegment`.
- :mod:`~baselines.features.merge`: Mahalanobis test and information fusion of line estimates.
- :mod:`~baselines.features.corners`: corners as line intersections with their covariance;
  :class:`Corner`.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from baselines.features.corners import Corner, CornerConfig, extract_corners, intersect_lines
from baselines.features.lines import (
    LineExtractionConfig,
    LineSegment,
    extract_lines,
    extract_lines_from_points,
    fit_line,
    range_sigma,
)
from baselines.features.merge import fuse_lines, line_mahalanobis, merge_groups

__all__ = [
    "Corner",
    "CornerConfig",
    "LineExtractionConfig",
    "LineSegment",
    "extract_corners",
    "extract_features",
    "extract_lines",
    "extract_lines_from_points",
    "fit_line",
    "fuse_lines",
    "intersect_lines",
    "line_mahalanobis",
    "merge_groups",
    "range_sigma",
]


def extract_features(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    line_config: LineExtractionConfig | None = None,
    corner_config: CornerConfig | None = None,
) -> tuple[list[LineSegment], list[Corner]]:
    """Lines and corners of one scan (:func:`extract_lines` then :func:`extract_corners`).

    Args:
        ranges: Ranges [m], shape ``(n,)``, ``0`` for no return.
        angles: Beam angles [rad], shape ``(n,)``, in scan order.
        sigma: Range standard deviation [m], scalar or shape ``(n,)``.
        line_config: Settings of the line extraction.
        corner_config: Settings of the corner extraction.

    Returns:
        ``(lines, corners)``; each corner's ``lines`` index ``lines``.
    """
    lines = extract_lines(ranges, angles, sigma, line_config)
    return lines, extract_corners(lines, corner_config)
