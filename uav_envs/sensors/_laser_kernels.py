"""Compiled measurement model of the batched laser sample (:func:`uav_envs.sensors.laser.sample_lasers`).

:meth:`uav_envs.sensors.laser.Laser.measure` is a chain of about fifteen element-wise ``numpy``
calls over a scan (the valid window, the data sheet's noise bands, the noise, the dropouts, the
quantisation, the clip, the no-return value and the ``float32`` cast); over the scans of many
lasers each call is a pass over memory of its own. :func:`measure_rows` makes one pass: per
beam the same IEEE operations in the same order (products, sums and quotients rounded as
``numpy`` rounds them, no fused multiply-adds: ``numba`` without fast-math), ``numpy.round`` as
``rint`` (what it calls for zero decimals), ``numpy.clip`` and ``numpy.where`` as their
comparisons, so every reading equals the single path's to the bit. The random draws stay with
the caller (each laser's own generator).

Imported only by the batched sample, so that a single environment does not load ``numba``.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from uav_envs.frames import FloatArray


@numba.njit(cache=True, nogil=True)
def measure_rows(
    true_ranges: FloatArray,
    normals: FloatArray,
    uniforms: FloatArray,
    min_range: float,
    max_range: float,
    noise_scale: float,
    thesis: bool,
    accuracy: float,
    bands: FloatArray,
    dropout: float,
    resolution: float,
    no_return: float,
) -> NDArray[np.float32]:
    """:meth:`~uav_envs.sensors.laser.Laser.measure` of the rows of ``true_ranges``.

    Args:
        true_ranges: True ranges ``(B, n)`` [m], ``inf`` for no hit.
        normals: Each row's standard normals ``(B, n)``, or ``(0, n)`` without noise
            (``noise_scale`` 0).
        uniforms: Each row's uniforms in ``[0, 1)`` ``(B, n)``, or ``(0, n)`` without dropouts.
        min_range: Shortest valid range [m].
        max_range: Longest valid range [m].
        noise_scale: The lasers' noise scale.
        thesis: The thesis's noise model (``(noise_scale * accuracy) * r``), else the data
            sheet's (``noise_scale * sigma(r)`` with ``bands``).
        accuracy: The spec's relative range accuracy.
        bands: The spec's ``range_bands`` ``(k, 3)``: upper range [m], absolute [m], relative.
        dropout: Dropout probability (used with ``uniforms``).
        resolution: Quantisation step [m].
        no_return: The reading of an invalid beam [m].

    Returns:
        ``float32`` readings ``(B, n)`` [m].
    """
    b, n = true_ranges.shape
    out = np.empty((b, n), dtype=np.float32)
    noisy = normals.shape[0] > 0
    drops = uniforms.shape[0] > 0
    last = bands.shape[0] - 1
    for i in range(b):
        for k in range(n):
            r = true_ranges[i, k]
            valid = r >= min_range and r <= max_range
            if not valid:
                r = 0.0
            if noisy:
                if thesis:
                    sigma = (noise_scale * accuracy) * r
                else:
                    # LaserSpec.noise_sigma: the bands from the last to the first, each
                    # replacing the value where r is within its upper range.
                    s = accuracy * r
                    for j in range(last, -1, -1):
                        if r <= bands[j, 0]:
                            s = bands[j, 1] + bands[j, 2] * r
                    sigma = noise_scale * s
                r = r + sigma * normals[i, k]
            if drops:
                valid = valid and uniforms[i, k] >= dropout
            x = np.rint(r / resolution) * resolution
            # numpy.clip: min(max(x, lo), hi) with its comparisons.
            x = x if x > min_range else min_range
            x = x if x < max_range else max_range
            out[i, k] = np.float32(x) if valid else np.float32(no_return)
    return out


__all__ = ["measure_rows"]
