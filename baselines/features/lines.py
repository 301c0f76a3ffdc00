"""Line features of a 2-D laser scan (thesis section 8.3.2 and 9.2.1, eqs. (8.22)-(8.24)).

Frames and parameters. Beam ``k`` has range ``rho_k`` and angle ``phi_k``; its point is
``(rho_k cos(phi_k), rho_k sin(phi_k))`` (eqs. (9.10)-(9.11)). With the simulator's laser
(:mod:`uav_envs.sensors.laser`) the frame is the scanner's: ``x`` forward, ``y`` right, angles
positive from ``x`` towards ``y``; the algorithms here use nothing beyond that formula, so a
log in a ``y``-left frame (the Intel data, first beam at ``-90°``) works unchanged and its
results are in its own frame. A line is ``x cos(alpha) + y sin(alpha) = r`` with ``r >= 0``:
``alpha`` is the direction of the normal from the scanner to the line (measured like the beam
angles) and ``r`` its distance. Eq. (8.23) orders the mean ``(r, theta)``; here it is
``(alpha, r)`` and the covariance (8.24) is ordered the same way.

The four steps of section 8.3.2:

1. Clustering. Valid returns are cut into clusters where consecutive points jump further than
   the adaptive breakpoint distance ``rho sin(dphi) / sin(lambda - dphi) + k sigma`` (Borges and
   Aldon, the thesis's ref. [12]; ``dphi`` is the angle between the two beams, so missing beams
   widen it) or where more than ``max_missing`` beams in a row have no return. Each cluster is
   split recursively at the point farthest from the chord of its end points while that distance
   exceeds ``split_distance + split_sigma * sigma`` (section 8.3.2 steps 1-5, Fig. 9.3). The
   split is done for all clusters at once, one level per pass. Split points, which lie on two
   lines, are left out of both fits.
2. Line fitting. Each cluster gets the maximum-likelihood line of Pfister et al. (ref. [59]):
   a point's perpendicular distance to the line has the variance of its range noise projected
   onto the normal, ``s_k^2 = sigma_k^2 cos^2(phi_k - alpha) + (rho_k sigma_phi)^2
   sin^2(phi_k - alpha)``, which depends on ``alpha``; the fit alternates the weighted total
   least squares line for fixed weights with new weights until ``alpha`` converges. The
   covariance (8.24) is the inverse Fisher information of ``(alpha, r)`` from the residuals
   ``d_k = x_k cos(alpha) + y_k sin(alpha) - r``, whose gradients are ``(t_k, -1)`` with
   ``t_k = -x_k sin(alpha) + y_k cos(alpha)`` the along-line coordinate:
   ``Sigma = [[sum w t^2, -sum w t], [-sum w t, sum w]]^-1``, ``w = 1 / s^2``. Around the
   fits, each boundary between two segments of a cluster moves to where the two lines explain
   the returns best, short segments are handed to neighbouring lines that explain them, and a
   segment whose returns fail the chi-square test of one line is cut where two lines fit best
   (steps that the chord threshold misses in 1 % noise).
3. Merging and filtering. Segments with too few returns or too short are dropped (furniture
   legs, clutter); collinear segments anywhere in the scan are merged by Mahalanobis distance
   under a chi-square gate (:mod:`baselines.features.merge`) and refitted from all their
   returns, unless the merged line fails the chi-square test of those returns.
4. Corners: :mod:`baselines.features.corners`.

The steps run as compiled loops over the returns and segments of the scan
(:mod:`baselines.features.kernels`, ``numba``), so that a 1081-beam scan costs a few hundred
microseconds instead of the per-call overhead of about a thousand small numpy calls.
``tests/baselines/features/reference_extraction.py`` keeps the earlier, array-based
implementation, and a test checks that both give the same lines and corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.features import kernels
from baselines.features.merge import DEFAULT_MERGE_GATE

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Floor on ``cos^2`` of the incidence angle in the perpendicular variance, so that a return at
#: grazing incidence (its range noise along the line) cannot take all the weight of a fit.
GRAZING_FLOOR = kernels.GRAZING_FLOOR


@dataclass(frozen=True)
class LineSegment:
    """A line feature, eqs. (8.22)-(8.24): polar parameters, covariance and extent.

    Attributes:
        alpha: Direction of the line's normal from the scanner [rad], in ``[-pi, pi)``.
        r: Distance of the line from the scanner, ``>= 0`` [m].
        covariance: Covariance of ``(alpha, r)`` [rad^2, rad m; rad m, m^2], shape ``(2, 2)``.
        end_points: The extreme fitted points projected onto the line [m], shape ``(2, 2)``,
            row 0 at the smaller beam angle.
        n_points: Number of returns fitted.
        indices: Beam indices of those returns (into the input scan), shape ``(n_points,)``,
            increasing.
        pieces: End points of the split segments merged into this line [m], shape
            ``(2 k, 2)`` (rows ``2 i`` and ``2 i + 1`` are piece ``i``); equal to
            ``end_points`` for a line of one piece. Corners are looked for near these.
    """

    alpha: float
    r: float
    covariance: FloatArray
    end_points: FloatArray
    n_points: int
    indices: IntArray
    pieces: FloatArray = field(repr=False)

    @property
    def params(self) -> FloatArray:
        """``(alpha, r)`` [rad, m], shape ``(2,)``."""
        return np.array([self.alpha, self.r])

    @property
    def normal(self) -> FloatArray:
        """Unit normal from the scanner towards the line, shape ``(2,)``."""
        return np.array([math.cos(self.alpha), math.sin(self.alpha)])

    @property
    def direction(self) -> FloatArray:
        """Unit direction along the line from ``end_points[0]`` to ``end_points[1]``, shape ``(2,)``."""
        return np.array([-math.sin(self.alpha), math.cos(self.alpha)])

    @property
    def length(self) -> float:
        """Distance between the end points [m]."""
        return float(np.hypot(*(self.end_points[1] - self.end_points[0])))

    def distances(self, points: ArrayLike) -> FloatArray:
        """Signed perpendicular distances of points from the line [m], shape ``(k,)``.

        Args:
            points: ``(x, y)`` [m], shape ``(k, 2)``; positive beyond the line (away from the
                scanner).
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.asarray(p @ self.normal - self.r)


@dataclass(frozen=True)
class LineExtractionConfig:
    """Settings of :func:`extract_lines`.

    Attributes:
        split_distance: Fixed part of the split threshold [m] (section 8.3.2 step 4).
        split_sigma: Multiple of the farthest point's range sigma added to the threshold, so
            that noise alone (about 1 % of the range) rarely splits a wall.
        breakpoint_angle: ``lambda`` of the adaptive breakpoint detector [rad]: the shallowest
            incidence on a wall that still keeps its returns in one cluster.
        breakpoint_sigma: Multiple of the range sigma added to the breakpoint distance.
        max_missing: Most consecutive no-return beams bridged inside a cluster.
        absorb_points: Segments with fewer returns are handed to their neighbouring lines when
            those explain them (chi-square test), before merging.
        max_refits: Rounds of splitting segments whose returns fail the chi-square test of one
            line (each round costs one more fit).
        min_points: Fewest returns of a segment (fewer are dropped before merging).
        min_length: Shortest segment [m] (furniture legs and clutter are shorter; dropped
            before merging, so collinear legs do not make a line).
        merge: Merge collinear segments across the scan.
        merge_gate: Chi-square gate of the merge test (2 degrees of freedom).
        merge_model_sigma: ``(sigma_alpha [rad], sigma_r [m])`` of the model error added to
            the merge test's covariance (walls are not perfectly straight).
        merge_max_gap: Largest gap along a line between merged pieces [m].
        angle_sigma: Standard deviation of the beam angles [rad] (0 for the Hokuyo scanners,
            whose encoder makes the angle exact to within the range noise).
        max_range: Readings at or beyond this are no return [m] (0 is always no return).
        max_iterations: Iterations of the maximum-likelihood fit.
        tolerance: Convergence threshold on the change of ``alpha`` [rad].
    """

    split_distance: float = 0.02
    split_sigma: float = 5.0
    breakpoint_angle: float = math.radians(10.0)
    breakpoint_sigma: float = 3.0
    max_missing: int = 2
    absorb_points: int = 40
    max_refits: int = 2
    min_points: int = 6
    min_length: float = 0.3
    merge: bool = True
    merge_gate: float = DEFAULT_MERGE_GATE
    merge_model_sigma: tuple[float, float] = (math.radians(0.5), 0.01)
    merge_max_gap: float = 2.0
    angle_sigma: float = 0.0
    max_range: float = math.inf
    max_iterations: int = 8
    tolerance: float = 1e-7

    def __post_init__(self) -> None:
        checks = {
            "split_distance": self.split_distance >= 0.0,
            "split_sigma": self.split_sigma >= 0.0,
            "breakpoint_angle": 0.0 < self.breakpoint_angle < math.pi / 2,
            "breakpoint_sigma": self.breakpoint_sigma >= 0.0,
            "max_missing": self.max_missing >= 0,
            "absorb_points": self.absorb_points >= 0,
            "max_refits": self.max_refits >= 0,
            "min_points": self.min_points >= 2,
            "min_length": self.min_length >= 0.0,
            "merge_gate": self.merge_gate > 0.0,
            "merge_model_sigma": len(self.merge_model_sigma) == 2 and min(self.merge_model_sigma) >= 0.0,
            "merge_max_gap": self.merge_max_gap >= 0.0,
            "angle_sigma": self.angle_sigma >= 0.0,
            "max_range": self.max_range > 0.0,
            "max_iterations": self.max_iterations >= 1,
            "tolerance": self.tolerance > 0.0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            values = ", ".join(f"{name}={getattr(self, name)!r}" for name in bad)
            raise ValueError(f"LineExtractionConfig: invalid {values}")


def range_sigma(ranges: ArrayLike, accuracy: float = 0.01, resolution: float = 0.001) -> FloatArray:
    """Per-beam range standard deviation of a Hokuyo-like scanner [m], shape ``(n,)``.

    ``sqrt((accuracy rho)^2 + resolution^2 / 12)``: the about 1 % range accuracy of Table 3.2
    and the quantisation to ``resolution``.

    Args:
        ranges: Ranges [m], shape ``(n,)``.
        accuracy: Standard deviation as a fraction of the range.
        resolution: Quantisation step [m].
    """
    r = np.asarray(ranges, dtype=np.float64)
    return np.asarray(np.sqrt((accuracy * r) ** 2 + resolution**2 / 12.0))


# ------------------------------------------------------------------------------------ fitting
def _fit(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    lab: IntArray,
    m: int,
    alpha0: FloatArray,
    max_iterations: int,
    tolerance: float,
    with_covariance: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Maximum-likelihood lines of all labelled point groups at once.

    Args:
        x: Point coordinates [m], shape ``(k,)`` (only labelled points).
        y: As ``x``.
        phi: Beam angles of the points [rad], shape ``(k,)``.
        var_rho: Range variances [m^2], shape ``(k,)``.
        var_phi: Angular variance times range squared, ``(rho sigma_phi)^2`` [m^2], shape ``(k,)``.
        lab: Group of each point, ``0 .. m-1``, shape ``(k,)``, sorted, every group present.
        m: Number of groups.
        alpha0: Initial normal angles [rad], shape ``(m,)``.
        max_iterations: Iterations at most.
        tolerance: Stop when no ``alpha`` changes more than this [rad].
        with_covariance: Compute the covariance (else it is returned empty, and ``t`` too).

    Returns:
        ``(alpha, r, covariance, t)``: shapes ``(m,)``, ``(m,)``, ``(m, 2, 2)`` and the
        along-line coordinate of every point ``(k,)`` [m].
    """
    alpha, r, state = _fit_lines(x, y, phi, var_rho, var_phi, lab, m, alpha0, max_iterations, tolerance)
    if not with_covariance:
        return alpha, r, np.empty((0, 2, 2)), np.empty(0)
    cov, t = _fit_covariance(state, alpha)
    return alpha, r, cov, t


class _FitState(NamedTuple):
    """What :func:`_fit_covariance` needs of a :func:`_fit_lines` call."""

    phi: FloatArray
    var_rho: FloatArray
    var_phi: FloatArray
    lab: IntArray
    m: int
    starts: IntArray
    cx: FloatArray
    cy: FloatArray
    dx: FloatArray
    dy: FloatArray
    angular: bool


def _fit_lines(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    lab: IntArray,
    m: int,
    alpha0: FloatArray,
    max_iterations: int,
    tolerance: float,
) -> tuple[FloatArray, FloatArray, _FitState]:
    """The iterations of :func:`_fit` (same arguments): ``(alpha, r, state)``, no covariance yet."""
    # Groups are contiguous runs of the sorted labels: one reduceat sums all moments at once.
    starts = (np.concatenate(([True], lab[1:] != lab[:-1]))).nonzero()[0]
    count = (np.concatenate((starts[1:], [lab.size])) - starts).astype(np.float64)
    # Centre each group on its plain mean, so the moments below do not cancel digits.
    cx = np.add.reduceat(x, starts) / count
    cy = np.add.reduceat(y, starts) / count
    dx = x - cx[lab]
    dy = y - cy[lab]
    # Rows (not columns): the per-group sums then run along contiguous memory.
    moments = np.empty((6, x.size))
    moments[0] = 1.0
    moments[1], moments[2] = dx, dy
    np.multiply(dx, dx, out=moments[3])
    np.multiply(dy, dy, out=moments[4])
    np.multiply(dx, dy, out=moments[5])
    angular = bool(var_phi.any())  # else the angular term is exactly zero and is skipped
    alpha = alpha0.copy()
    for it in range(max_iterations):
        w = _weights(phi - alpha[lab], var_rho, var_phi, angular)
        sums = np.add.reduceat(moments * w, starts, axis=1)
        _, mx, my, exx, eyy, exy = sums / sums[0]  # weighted means of the moments
        sxx = exx - mx * mx
        syy = eyy - my * my
        sxy = exy - mx * my
        new = 0.5 * np.arctan2(-2.0 * sxy, syy - sxx)  # weighted total least squares normal
        r = (cx + mx) * np.cos(new) + (cy + my) * np.sin(new)
        new = np.where(r < 0.0, new + np.pi, new)
        if it == max_iterations - 1:
            alpha = np.remainder(new + np.pi, 2.0 * np.pi) - np.pi
            break
        step = np.abs(np.remainder(new - alpha + np.pi, 2.0 * np.pi) - np.pi)
        alpha = np.remainder(new + np.pi, 2.0 * np.pi) - np.pi
        if float(step.max()) < tolerance:
            break
    return alpha, np.abs(r), _FitState(phi, var_rho, var_phi, lab, m, starts, cx, cy, dx, dy, angular)


def _fit_covariance(state: _FitState, alpha: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Covariance (8.24) of the lines of :func:`_fit_lines` at ``alpha``, and the along-line
    coordinate of every point: shapes ``(m, 2, 2)`` and ``(k,)``."""
    phi, var_rho, var_phi, lab, m, starts, cx, cy, dx, dy, angular = state
    # Fisher information of (alpha, r) at the estimate (see the module docstring).
    sa, ca = np.sin(alpha), np.cos(alpha)
    w = _weights(phi - alpha[lab], var_rho, var_phi, angular)
    t0 = -cx * sa + cy * ca  # along-line coordinate of each group's mean
    tc = -dx * sa[lab] + dy * ca[lab]  # along-line coordinate from the group's mean
    t = tc + t0[lab]
    wt = w * tc
    sw, st, stt = np.add.reduceat(np.stack([w, wt, wt * tc]), starts, axis=1)
    # det = sum w sum w t^2 - (sum w t)^2 does not change when t is shifted: compute it centred.
    det = sw * stt - st * st
    s1 = st + t0 * sw  # sum w t
    s2 = stt + 2.0 * t0 * st + t0 * t0 * sw  # sum w t^2
    cov = np.empty((m, 2, 2))
    cov[:, 0, 0] = sw / det
    cov[:, 0, 1] = cov[:, 1, 0] = s1 / det
    cov[:, 1, 1] = s2 / det
    return cov, t


def _weights(incidence: FloatArray, var_rho: FloatArray, var_phi: FloatArray, angular: bool) -> FloatArray:
    """Inverse perpendicular variances ``1 / s_k^2`` of returns at angle ``phi_k - alpha`` to the normal."""
    c2 = np.cos(incidence)
    c2 *= c2
    np.maximum(c2, GRAZING_FLOOR, out=c2)
    if angular:
        return np.asarray(1.0 / (var_rho * c2 + var_phi * (1.0 - c2)))
    return np.asarray(1.0 / (var_rho * c2))


def fit_line(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    angle_sigma: float = 0.0,
    max_iterations: int = 10,
    tolerance: float = 1e-9,
) -> tuple[FloatArray, FloatArray]:
    """Maximum-likelihood line through one cluster of returns, with its covariance (8.22)-(8.24).

    Args:
        ranges: Ranges [m], shape ``(k,)``, ``k >= 2``, all valid.
        angles: Beam angles [rad], shape ``(k,)``, in scan order.
        sigma: Range standard deviation [m], scalar or shape ``(k,)``, ``> 0``.
        angle_sigma: Beam-angle standard deviation [rad].
        max_iterations: Iterations at most.
        tolerance: Convergence threshold on ``alpha`` [rad].

    Returns:
        ``(params, covariance)``: ``(alpha, r)`` [rad, m], shape ``(2,)``, and its covariance,
        shape ``(2, 2)``.

    Raises:
        ValueError: For mismatched shapes, fewer than two returns, or non-positive or
            non-finite ranges or sigmas.
    """
    rho, phi, sig = _check_scan(ranges, angles, sigma, "fit_line")
    if rho.size < 2 or not np.all((rho > 0.0) & np.isfinite(rho)):
        raise ValueError(f"fit_line needs at least 2 returns with finite ranges > 0, got {rho.size}")
    x, y = rho * np.cos(phi), rho * np.sin(phi)
    lab = np.zeros(rho.size, dtype=np.intp)
    chord = np.array([y[0] - y[-1], x[-1] - x[0]])
    alpha0 = np.array([math.atan2(chord[1], chord[0])])
    alpha, r, cov, _ = _fit(
        x, y, phi, sig**2, (rho * angle_sigma) ** 2, lab, 1, alpha0, max_iterations, tolerance
    )
    return np.array([alpha[0], r[0]]), cov[0]


# ------------------------------------------------------------------------------ input checks
def _check_scan(ranges: ArrayLike, angles: ArrayLike, sigma: ArrayLike, who: str) -> tuple[FloatArray, ...]:
    rho = np.asarray(ranges, dtype=np.float64)
    phi = np.asarray(angles, dtype=np.float64)
    if rho.ndim != 1 or rho.shape != phi.shape:
        raise ValueError(
            f"{who}: ranges and angles must be 1-D of one shape, got {rho.shape} and {phi.shape}"
        )
    sig = np.asarray(sigma, dtype=np.float64)
    if sig.ndim == 0:
        sig = np.full(rho.shape, float(sig))
    if sig.shape != rho.shape:
        raise ValueError(f"{who}: range sigma must be a scalar or of shape {rho.shape}, got {sig.shape}")
    if not np.all(np.isfinite(phi)):
        raise ValueError(f"{who}: beam angles must be finite")
    return rho, phi, sig


# --------------------------------------------------------------------------------- extraction
def extract_lines(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    config: LineExtractionConfig | None = None,
) -> list[LineSegment]:
    """Line features of one scan: split-and-merge, ML fit, merging and filtering (section 8.3.2).

    Args:
        ranges: Ranges [m], shape ``(n,)``; ``0`` (the laser's no-return value), values at or
            beyond ``config.max_range`` and non-finite values are no return.
        angles: Beam angles [rad], shape ``(n,)``, monotonic (the scan order); see the module
            docstring for the frame.
        sigma: Range standard deviation of each beam [m], scalar or shape ``(n,)``, ``> 0``
            where the beam has a return (:func:`range_sigma` gives the scanners' 1 %).
        config: Settings (default :class:`LineExtractionConfig`).

    Returns:
        The lines, ordered by their first beam.

    Raises:
        ValueError: For mismatched shapes, non-finite angles or a non-positive sigma on a
            valid beam.
    """
    cfg = config if config is not None else LineExtractionConfig()
    rho_all, phi_all, sig_all = _check_scan(ranges, angles, sigma, "extract_lines")
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(rho_all) & (rho_all > 0.0) & (rho_all < cfg.max_range)
    beam = valid.nonzero()[0]
    rho, phi, sig = rho_all[beam], phi_all[beam], sig_all[beam]
    if not np.all(np.isfinite(sig) & (sig > 0.0)):
        raise ValueError("extract_lines: the range sigma must be finite and > 0 on every beam with a return")
    if beam.size < cfg.min_points:
        return []
    return _segments(_extract_valid(rho, phi, sig, beam, cfg))


_Extracted = tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray, FloatArray, IntArray]


def _extract_valid(
    rho: FloatArray, phi: FloatArray, sig: FloatArray, beam: IntArray, cfg: LineExtractionConfig
) -> _Extracted:
    """The lines of valid returns (finite ranges > 0, finite sigmas > 0), as arrays.

    Args:
        rho, phi, sig: Ranges [m], beam angles [rad] and range sigmas [m] of the valid returns,
            shape ``(k,)``, in scan order.
        beam: Their beam indices in the scan, shape ``(k,)``, increasing.
        cfg: Settings.

    Returns:
        ``(alpha, r, cov, ends, idx, idx_off, pieces, piece_off)`` of
        :func:`baselines.features.kernels.extract` (line ``k``'s beams are
        ``idx[idx_off[k]:idx_off[k + 1]]``, its pieces ``pieces[piece_off[k]:piece_off[k + 1]]``).
    """
    # One dtype and layout per array, so that the kernel is compiled (and cached) only once.
    rho, phi, sig = (np.ascontiguousarray(v, np.float64) for v in (rho, phi, sig))
    cphi, sphi = np.cos(phi), np.sin(phi)
    x, y = rho * cphi, rho * sphi
    return kernels.extract(
        x, y, rho, phi, cphi, sphi, sig, np.ascontiguousarray(beam, np.int64),
        # One type per argument, so that a setting given as an int does not compile anew.
        float(cfg.breakpoint_angle), float(cfg.breakpoint_sigma), int(cfg.max_missing),
        float(cfg.split_distance), float(cfg.split_sigma), float(cfg.angle_sigma),
        int(cfg.absorb_points), int(cfg.max_refits), int(cfg.min_points), float(cfg.min_length),
        bool(cfg.merge), float(cfg.merge_gate), float(cfg.merge_model_sigma[0]) ** 2,
        float(cfg.merge_model_sigma[1]) ** 2, float(cfg.merge_max_gap), int(cfg.max_iterations),
        float(cfg.tolerance),
    )  # fmt: skip


def _segments(extracted: _Extracted) -> list[LineSegment]:
    """:class:`LineSegment` objects of :func:`_extract_valid`'s arrays."""
    alpha, r, cov, ends, idx, idx_off, pieces, piece_off = extracted
    bounds, piece_bounds = idx_off.tolist(), piece_off.tolist()
    alphas, rs = alpha.tolist(), r.tolist()
    return [
        LineSegment(
            alpha=alphas[k],
            r=rs[k],
            covariance=cov[k],
            end_points=ends[k],
            n_points=bounds[k + 1] - bounds[k],
            indices=idx[bounds[k] : bounds[k + 1]],
            pieces=pieces[piece_bounds[k] : piece_bounds[k + 1]],
        )
        for k in range(len(alphas))
    ]


def extract_lines_from_points(
    points: ArrayLike, sigma: ArrayLike, config: LineExtractionConfig | None = None
) -> list[LineSegment]:
    """:func:`extract_lines` for scan points ``(x, y)`` given in scan order.

    Args:
        points: Returns [m], shape ``(n, 2)``, in beam order, scanner at the origin.
        sigma: Range standard deviation [m], scalar or shape ``(n,)``.
        config: Settings.

    Returns:
        The lines; their ``indices`` index ``points``.

    Raises:
        ValueError: For a wrong shape.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"extract_lines_from_points: points must have shape (n, 2), got {p.shape}")
    return extract_lines(np.hypot(p[:, 0], p[:, 1]), np.unwrap(np.arctan2(p[:, 1], p[:, 0])), sigma, config)
