"""Planar localization against a known map of corners and walls (thesis section 9.2.1, Table 9.1).

The thesis tracks the planar pose ``(x, y, psi)`` of the UAV frame by frame from one horizontal
laser scan, under three assumptions: the scene is sparse lines and corners, the walls lie at
multiples of a constant angle ``alpha`` (90 deg, 45 deg, ...), and the corners are known.

1. **Features**: the scan is levelled with the IMU's roll and pitch, lines are extracted by
   split-and-merge and corners taken where two lines meet
   (:func:`baselines.features.extract_lines_from_points`, :func:`baselines.features.extract_corners`).
2. **Heading**, eqs. (9.1)-(9.3): a wall seen at direction ``beta_l`` in the heading frame lies
   at ``psi + beta_l = n alpha`` in the map, so ``delta psi = -((psi_{t-1} + beta_l) % alpha)``
   with the symmetric remainder (9.2). The thesis uses the longest line; here the
   inverse-variance mean deviation of the lines at least ``heading_min_length`` long that agree
   within ``heading_consensus`` with the deviation supported by the greatest total line length
   (a piece of furniture off the wall grid, a line fitted across an occlusion or a row of
   pillars is left out, even when it is the longest line).
3. **Association**, eqs. (9.4)-(9.5): the observed corners are moved into the map with the new
   heading and the previous position and paired with the nearest known corner of the same
   convexity within ``corner_gate``. Further rounds (``iterations``) pair again from the new
   position and keep only pairs within the chi-square gate of the corner's covariance: a
   feature corner misplaced by an occlusion or a window reveal is rejected there.
4. **Position**, eqs. (9.6)-(9.7): the increment is the weighted mean of the paired
   displacements ``p_i - q_{j,m}``, ``w_j`` the inverse variance of the corner (nearer corners
   are more precise). When fewer than ``min_corners`` corners pair, lines paired with known
   walls (same direction, the middle of the observed piece within ``wall_gate`` of the wall's
   line, overlapping the wall) add one equation each, ``N^T delta = d - N^T M`` (the wall's
   normal ``N`` and offset ``d``, the piece's middle ``M`` in the map, so that the small
   direction error of a short piece is not multiplied by its distance from the map origin), and
   the increment is the weighted least-squares solution of all of them; with corners alone that
   solution is exactly (9.7).

**Wall ends** (an extension; the thesis pairs corners and, here, walls only). Between parallel
walls (a corridor, a room seen across) the lines fix only the position across them; along them
the estimate runs on the IMU. A wall that ends in view (a door jamb, a wall's free end, the edge
of a window's reveal) gives that direction back: where the two beams beyond a line's last return
read nothing, or farther than the line's continuation by more than ``wall_end_jump``, the wall
visibly stops there (:meth:`PlanarLocalizer.open_ends`; a nearer return is an occlusion, and a
continuation beyond 0.95 of the range or outside the field of view proves nothing, so those ends
stay closed). The end lies between the last return and the next beam's crossing of the line: its
midpoint is taken, with one twelfth of the gap's square as variance along the line. With
``wall_end_gate`` positive (0.4 m by default), each open end of a line paired with a known wall adds the row
``U . delta = t_end - U . E`` when the wall's end on the same side lies within the gate along it
(``U`` the wall's direction, ``E`` the observed end moved into the map, ``t_end`` the end's
position along ``U``), in the same least squares as the walls. The jamb of a 0.2 m wall, too short
for a line, is no corner; its long face's end is.

**Heading ambiguity.** (9.1) returns the deviation from the *nearest* multiple of ``alpha``, so
a turn of more than ``alpha / 2`` between two scans is read as a turn of ``alpha`` less in the
other direction, and nothing in the lines tells the two apart. The thesis relies on a 10 Hz
scanner and gentle flight. Here a heading step larger than ``max_heading_step`` (default
``alpha / 4``) is reported as :attr:`LocalizationResult.heading_ambiguous` and
``heading_valid = False``; the localizer then also tries the headings one ``alpha`` either side
and keeps the one whose corners pair best (most pairs, then the smallest residual), so the
known corners can resolve the ambiguity, but the flag stays set for that scan. Passing the
IMU's yaw (``yaw_imu``) predicts the heading by the yaw change since the last scan, so only the
gyro's drift between two scans has to be within ``alpha / 2``.

Pure numpy; takes no ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.features import (
    Corner,
    CornerConfig,
    LineExtractionConfig,
    LineSegment,
    extract_corners,
    extract_lines,
    range_sigma,
)
from baselines.features.corners import _corners_of
from baselines.features.lines import _extract_valid, _segments
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization import kernels
from uav_envs.frames import FloatArray, euler_to_rotation

if TYPE_CHECKING:
    from uav_envs.maps.model import FloorPlan


def angle_remainder(a: ArrayLike, b: float) -> FloatArray:
    """The symmetric remainder ``a % b`` of eq. (9.2): ``a mod b`` in ``[-b/2, b/2)`` [rad].

    Args:
        a: Angles [rad], any shape.
        b: The constant angle ``alpha`` [rad], ``> 0``.
    """
    m = np.mod(np.asarray(a, dtype=np.float64), b)
    return np.asarray(np.where(m < b / 2.0, m, m - b))


@dataclass(frozen=True)
class KnownMap:
    """The known features the localizer matches against (Assumptions 2 and 3 of section 9.1).

    Attributes:
        corners: Known corners ``(x, y)`` in the map frame [m], shape ``(m, 2)``.
        wall_angle: Walls lie at multiples of this angle [rad]; ``pi`` must be a multiple of it.
        convex: Per corner, ``True`` if it sticks out into free space, shape ``(m,)``; ``None``
            pairs corners of either kind.
        walls: Known wall segments, end points ``(x, y)`` [m], shape ``(k, 2, 2)``; used only
            when too few corners pair. ``None`` for none.
    """

    corners: FloatArray
    wall_angle: float
    convex: NDArray[np.bool_] | None = None
    walls: FloatArray | None = None

    def __post_init__(self) -> None:
        c = np.asarray(self.corners, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 2 or not np.all(np.isfinite(c)):
            raise ValueError(f"KnownMap: corners must be finite with shape (m, 2), got {c.shape}")
        object.__setattr__(self, "corners", c)
        if not (0.0 < self.wall_angle <= math.pi / 2):
            raise ValueError(f"KnownMap: wall_angle must be in (0, pi/2] rad, got {self.wall_angle}")
        k = math.pi / self.wall_angle
        if abs(k - round(k)) > 1e-6:
            raise ValueError(f"KnownMap: pi must be a multiple of wall_angle, got {self.wall_angle} rad")
        if self.convex is not None:
            v = np.asarray(self.convex, dtype=bool).reshape(-1)
            if v.shape != (len(c),):
                raise ValueError(f"KnownMap: convex must have shape ({len(c)},), got {v.shape}")
            object.__setattr__(self, "convex", v)
        if self.walls is not None:
            w = np.asarray(self.walls, dtype=np.float64)
            if w.ndim != 3 or w.shape[1:] != (2, 2):
                raise ValueError(f"KnownMap: walls must have shape (k, 2, 2), got {w.shape}")
            object.__setattr__(self, "walls", w)


def known_map_from_plan(plan: FloorPlan, height: float = 1.0) -> KnownMap:
    """Build a :class:`KnownMap` from a :class:`uav_envs.maps.FloorPlan` at the scan height.

    Args:
        plan: A floor plan (its ``corners``, ``wall_lines`` and ``wall_angle``).
        height: Height of the laser's scan plane above the floor [m].
    """
    corners = np.asarray(plan.corners(height), dtype=np.float64)
    walls = np.asarray(plan.wall_lines(height), dtype=np.float64)
    return KnownMap(corners[:, :2], float(plan.wall_angle), corners[:, 2] > 0.0, walls)


@dataclass(frozen=True)
class PlanarLocalizerConfig:
    """Settings of :class:`PlanarLocalizer`.

    Attributes:
        mount_rotation: Scanner-to-body rotation, shape ``(3, 3)``.
        mount_position: Scanner origin in the body frame (FRD) [m], shape ``(3,)``.
        max_range: Readings at or beyond are no return [m].
        range_accuracy: Relative range noise of the scanner (1 % for the Hokuyo, Table 3.2).
        heading_min_length: Shortest line used for the heading (9.1) [m] (Fig. 9.4: longer
            lines give a better direction).
        heading_consensus: Lines whose deviation (9.1) differs from the consensus by more are
            not averaged into the heading [rad].
        heading_model_sigma: Direction error of a wall added to each line's (walls are not
            exactly straight nor exactly at multiples of the angle) [rad].
        max_heading_step: Larger heading steps between two scans are reported as ambiguous
            [rad]; ``None`` for a quarter of the wall angle.
        corner_gate: Largest distance of an observed corner from its known corner [m] (9.4).
        min_corners: With fewer paired corners, lines paired with known walls are added.
        wall_gate: Largest distance of an observed line from its known wall [m].
        wall_angle_gate: Largest direction difference of a line from its known wall [rad].
        model_sigma: Standard deviation added to every feature's position [m] (map error).
        refine_gate: Chi-square gate (2 degrees of freedom, default 99.9 %) on a corner pair's
            displacement in the rounds after the first.
        iterations: Most rounds of association and increment per scan (the thesis does one,
            with the distance gate; the later rounds use the chi-square gate too).
        converged: A refined round that moves the position by less ends the rounds [m].
        wall_end_gate: Largest distance along a known wall between an observed open line end
            and the wall's end [m] (see *Wall ends* in the module docstring); 0 uses no ends.
        wall_end_jump: A beam beyond a line's last return opens the end when it reads farther
            than the line's continuation by more than this, or nothing [m].
        line_config: Line extraction settings.
        corner_config: Corner extraction settings.
    """

    mount_rotation: FloatArray = field(default_factory=lambda: np.eye(3))
    mount_position: FloatArray = field(default_factory=lambda: np.zeros(3))
    max_range: float = 30.0
    range_accuracy: float = 0.01
    heading_min_length: float = 1.0
    heading_consensus: float = math.radians(0.5)
    heading_model_sigma: float = math.radians(0.05)
    max_heading_step: float | None = None
    corner_gate: float = 0.5
    min_corners: int = 2
    wall_gate: float = 0.3
    wall_angle_gate: float = math.radians(5.0)
    model_sigma: float = 0.01
    refine_gate: float = 13.8
    iterations: int = 3
    converged: float = 1e-4
    wall_end_gate: float = 0.4
    wall_end_jump: float = 0.3
    line_config: LineExtractionConfig = field(default_factory=LineExtractionConfig)
    corner_config: CornerConfig = field(default_factory=CornerConfig)

    def __post_init__(self) -> None:
        checks = {
            "mount_rotation": np.shape(self.mount_rotation) == (3, 3),
            "mount_position": np.shape(self.mount_position) == (3,),
            "max_range": self.max_range > 0.0,
            "range_accuracy": self.range_accuracy > 0.0,
            "heading_min_length": self.heading_min_length >= 0.0,
            "heading_consensus": self.heading_consensus > 0.0,
            "heading_model_sigma": self.heading_model_sigma >= 0.0,
            "max_heading_step": self.max_heading_step is None or self.max_heading_step > 0.0,
            "corner_gate": self.corner_gate > 0.0,
            "min_corners": self.min_corners >= 0,
            "wall_gate": self.wall_gate > 0.0,
            "wall_angle_gate": self.wall_angle_gate > 0.0,
            "model_sigma": self.model_sigma >= 0.0,
            "refine_gate": self.refine_gate > 0.0,
            "iterations": self.iterations >= 1,
            "converged": self.converged >= 0.0,
            "wall_end_gate": self.wall_end_gate >= 0.0,
            "wall_end_jump": self.wall_end_jump > 0.0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"PlanarLocalizerConfig: invalid {', '.join(bad)}")


@dataclass(frozen=True)
class LocalizationResult:
    """One scan's estimate.

    Attributes:
        pose: ``(x, y, yaw)`` of the CG in the map frame [m, m, rad], shape ``(3,)``.
        covariance: Of ``pose``, shape ``(3, 3)`` (position from the paired features, heading
            from the lines; infinite where not observed).
        n_corners_matched: Corners paired with known corners.
        n_walls_matched: Lines paired with known walls (0 unless corners were few).
        n_ends_matched: Open line ends paired with the ends of those walls (``wall_end_gate``).
        heading_valid: A long line corrected the heading and the step was not ambiguous.
        heading_ambiguous: The heading step exceeded ``max_heading_step``; see the module
            docstring.
        position_valid: The paired features fixed both position axes.
        information: Information matrix of the position, ``N^T W N`` of the paired features'
            rows (9.7) [1/m^2], shape ``(2, 2)``. Where the features fix one direction only (one
            wall, or parallel walls, and fewer than two corners: ``position_valid`` false) it is
            of rank one and ``pose`` has moved along that direction alone, the position along the
            walls staying at the start; zeros when nothing paired.
    """

    pose: FloatArray
    covariance: FloatArray
    n_corners_matched: int
    n_walls_matched: int
    heading_valid: bool
    heading_ambiguous: bool
    position_valid: bool
    information: FloatArray = field(default_factory=lambda: np.zeros((2, 2)))
    n_ends_matched: int = 0


@dataclass
class _Fix:
    delta: FloatArray
    info: FloatArray
    n_corners: int
    n_walls: int
    cost: float
    #: The normal equations' matrix where ``info`` is left zero as degenerate (rank one).
    partial_info: FloatArray | None = None
    n_ends: int = 0


def mounted_config(base: PlanarLocalizerConfig, laser: LaserGeometry) -> PlanarLocalizerConfig:
    """``base`` with the scanner's mounting and range taken from ``laser``.

    Args:
        base: The localizer settings.
        laser: The scanner: ``mount_rotation`` (3, 3), ``mount_position`` (3,) [m] and
            ``max_range`` [m]; readings from 0.999 of the range on count as no return.
    """
    return replace(
        base,
        mount_rotation=np.asarray(laser.mount_rotation, dtype=np.float64),
        mount_position=np.asarray(laser.mount_position, dtype=np.float64),
        max_range=float(laser.max_range) * 0.999,
    )


class PlanarLocalizer:
    """Frame-by-frame planar pose tracking against a :class:`KnownMap`, section 9.2.1.

    Args:
        known: The known corners, walls and wall angle.
        config: Settings (default :class:`PlanarLocalizerConfig`).
    """

    def __init__(self, known: KnownMap, config: PlanarLocalizerConfig | None = None) -> None:
        self.known = known
        self.config = config if config is not None else PlanarLocalizerConfig()
        step = self.config.max_heading_step
        self._max_step = known.wall_angle / 4.0 if step is None else step
        self._walls: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None = None
        self._wall_offsets = np.zeros(0)
        if known.walls is not None and len(known.walls):
            d = known.walls[:, 1] - known.walls[:, 0]
            length = np.hypot(d[:, 0], d[:, 1])
            if np.any(length <= 0.0):
                raise ValueError("PlanarLocalizer: every known wall needs two distinct end points")
            u = d / length[:, None]
            normal = np.column_stack([u[:, 1], -u[:, 0]])
            self._walls = (normal, u, np.einsum("ij,ij->i", u, known.walls[:, 0]), length)
            self._wall_offsets = np.einsum("ij,ij->i", normal, known.walls[:, 0])
        # The known features as the arrays kernels.increment takes (empty where absent).
        self._known_convex = (
            np.zeros(len(known.corners), dtype=bool) if known.convex is None else np.asarray(known.convex)
        )
        walls = (
            self._walls
            if self._walls is not None
            else (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0))
        )
        self._wall_arrays = (*(np.ascontiguousarray(w, dtype=np.float64) for w in walls), self._wall_offsets)
        self._trig: tuple[FloatArray, FloatArray, FloatArray] | None = None  # beam angles, cos, sin
        self._pose = np.zeros(3)
        self._yaw_imu: float | None = None
        self._started = False

    @property
    def pose(self) -> FloatArray:
        """Current ``(x, y, yaw)`` [m, m, rad], shape ``(3,)``."""
        return self._pose.copy()

    def reset(self, pose: ArrayLike) -> None:
        """Start from a known pose (the thesis needs the initial state).

        Args:
            pose: ``(x, y, yaw)`` [m, m, rad], shape ``(3,)``.

        Raises:
            ValueError: If ``pose`` is not 3 finite numbers.
        """
        p = np.asarray(pose, dtype=np.float64).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"PlanarLocalizer.reset: pose must be 3 finite numbers (x, y, yaw), got {p}")
        self._pose = np.array([p[0], p[1], wrap_angle(float(p[2]))])
        self._yaw_imu = None
        self._started = True

    # ------------------------------------------------------------------------------ features
    def level_points(
        self, ranges: ArrayLike, beam_angles: ArrayLike, roll: float, pitch: float
    ) -> FloatArray:
        """Valid returns in the heading frame (x forward, y right, level) [m], ``(k, 2)``, scan order."""
        r, a, ok = self._returns(ranges, beam_angles, roll, pitch)
        cos_a, sin_a = self._beam_trig(a)
        s = np.column_stack([r[ok] * cos_a[ok], r[ok] * sin_a[ok], np.zeros(int(ok.sum()))])
        body = s @ np.asarray(self.config.mount_rotation).T + np.asarray(self.config.mount_position)
        return np.asarray((body @ euler_to_rotation(roll, pitch, 0.0).T)[:, :2])

    def _returns(
        self, ranges: ArrayLike, beam_angles: ArrayLike, roll: float, pitch: float
    ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """The scan's ranges and angles, shape ``(n,)``, checked, and which beams returned."""
        r = np.asarray(ranges, dtype=np.float64).reshape(-1)
        a = np.asarray(beam_angles, dtype=np.float64).reshape(-1)
        if r.shape != a.shape:
            raise ValueError(f"PlanarLocalizer: ranges {r.shape} and beam_angles {a.shape} differ")
        if not (math.isfinite(roll) and math.isfinite(pitch)):
            raise ValueError(f"PlanarLocalizer: roll and pitch must be finite, got {roll}, {pitch}")
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(r) & (r > 0.0) & (r < self.config.max_range)
        return r, a, ok

    def open_ends(
        self, lines: list[LineSegment], ranges: ArrayLike, beam_angles: ArrayLike, roll: float, pitch: float
    ) -> tuple[FloatArray, FloatArray]:
        """The ends of ``lines`` where the wall visibly ends (*Wall ends*, module docstring).

        An end is open when the two beams beyond the line's last return both pass where the
        line would go on: each reads nothing or farther than the line's continuation by more
        than ``wall_end_jump``, and the continuation lies inside the field of view and within
        0.95 of the range (a line that runs out of range, or a nearer return in front of it, an
        occlusion, leaves the end closed).

        Args:
            lines: Lines of the levelled scan (:meth:`features` of the same scan).
            ranges: The scan [m], shape ``(n,)``.
            beam_angles: Its beam angles [rad], shape ``(n,)``.
            roll: Roll the scan was levelled with [rad].
            pitch: Pitch [rad].

        Returns:
            ``(points, variance)``: per line and end (first and last return in scan order) the
            end's position in the heading frame [m], shape ``(L, 2, 2)``, the midpoint between the
            last return and the next beam's crossing of the line, and its variance along the
            line [m^2], shape ``(L, 2)``, one twelfth of the square of that gap (``inf`` where the
            end is closed).
        """
        n_lines = len(lines)
        points = np.zeros((n_lines, 2, 2))
        var = np.full((n_lines, 2), math.inf)
        if not n_lines:
            return points, var
        r, a, ok = self._returns(ranges, beam_angles, roll, pitch)
        level = euler_to_rotation(roll, pitch, 0.0)
        cos_a, sin_a = self._beam_trig(a)
        mount = np.asarray(self.config.mount_rotation)
        d = (np.column_stack([cos_a, sin_a, np.zeros_like(a)]) @ mount.T @ level.T)[:, :2]
        o = (level @ np.asarray(self.config.mount_position))[:2]
        valid_beam = np.flatnonzero(ok)
        n_beams = a.size
        far = 0.95 * self.config.max_range
        jump = self.config.wall_end_jump
        for k, ln in enumerate(lines):
            normal = np.array([math.cos(ln.alpha), math.sin(ln.alpha)])
            offset = ln.r - float(normal @ o)
            dn = d @ normal  # (n,)
            beams = valid_beam[np.asarray(ln.indices)]
            for side, (b, step) in enumerate(((int(beams.min()), -1), (int(beams.max()), 1))):
                crossing: list[float] = []
                for m in (0, 1, 2):
                    bb = b + step * m
                    if not 0 <= bb < n_beams or dn[bb] <= 1e-3:
                        break
                    rho = offset / dn[bb]
                    if m and not (0.0 < rho < far and (not ok[bb] or r[bb] > rho + jump)):
                        break
                    crossing.append(rho)
                if len(crossing) < 3:
                    continue
                last = o + crossing[0] * d[b]
                beyond = o + crossing[1] * d[b + step]
                points[k, side] = 0.5 * (last + beyond)
                gap = beyond - last
                var[k, side] = float(gap @ gap) / 12.0
        return points, var

    def _beam_trig(self, angles: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``cos`` and ``sin`` of the beam angles, kept while the same angles come (every scan)."""
        kept = self._trig
        if kept is None or kept[0].shape != angles.shape or not np.array_equal(kept[0], angles):
            kept = (angles.copy(), np.cos(angles), np.sin(angles))
            self._trig = kept
        return kept[1], kept[2]

    def features(
        self, ranges: ArrayLike, beam_angles: ArrayLike, roll: float = 0.0, pitch: float = 0.0
    ) -> tuple[list[LineSegment], list[Corner]]:
        """Lines and corners of a levelled scan, in the heading frame (step 1)."""
        pts = self.level_points(ranges, beam_angles, roll, pitch)
        if len(pts) < self.config.line_config.min_points:
            return [], []
        # extract_lines_from_points, with the ranges computed once for the sigma and the lines.
        rho = np.hypot(pts[:, 0], pts[:, 1])
        sigma = range_sigma(rho, self.config.range_accuracy)
        phi = np.arctan2(pts[:, 1], pts[:, 0])
        if not (np.abs(np.diff(phi)) < math.pi).all():  # else np.unwrap returns phi unchanged
            phi = np.unwrap(phi)
        if ((rho > 0.0) & (rho < self.config.line_config.max_range)).all():
            # Every levelled return is valid (finite by construction): extract_lines without its
            # input checks and selection, and the corners from the same arrays.
            extracted = _extract_valid(rho, phi, sigma, np.arange(rho.size), self.config.line_config)
            alpha, r, cov, _, _, _, pieces, piece_off = extracted
            return _segments(extracted), _corners_of(
                alpha, r, cov, pieces, piece_off, self.config.corner_config
            )
        lines = extract_lines(rho, phi, sigma, self.config.line_config)
        return lines, extract_corners(lines, self.config.corner_config)

    # ------------------------------------------------------------------------------- update
    def update(
        self,
        ranges: ArrayLike,
        beam_angles: ArrayLike,
        roll: float = 0.0,
        pitch: float = 0.0,
        yaw_imu: float | None = None,
    ) -> LocalizationResult:
        """Track the pose over one scan, eqs. (9.1)-(9.7).

        Args:
            ranges: One scan [m], shape ``(n,)``; 0, non-finite or ``>= max_range`` is no return.
            beam_angles: Beam angles in the scanner frame [rad], shape ``(n,)``, monotonic.
            roll: IMU roll [rad].
            pitch: IMU pitch [rad].
            yaw_imu: IMU yaw [rad] (any offset); its change since the last scan predicts the
                heading before (9.1).

        Returns:
            The new estimate (the localizer keeps it as the previous pose for the next scan).

        Raises:
            RuntimeError: Before :meth:`reset`.
            ValueError: For mismatched or non-finite inputs.
        """
        if not self._started:
            raise RuntimeError("PlanarLocalizer.update: call reset(pose) with the initial pose first")
        lines, corners = self.features(ranges, beam_angles, roll, pitch)
        ends = None
        if self.config.wall_end_gate > 0.0 and self.known.walls is not None:
            ends = self.open_ends(lines, ranges, beam_angles, roll, pitch)
        return self.update_features(lines, corners, yaw_imu, ends)

    def update_features(
        self,
        lines: list[LineSegment],
        corners: list[Corner],
        yaw_imu: float | None = None,
        ends: tuple[FloatArray, FloatArray] | None = None,
    ) -> LocalizationResult:
        """Steps 2-4 of :meth:`update` on features already extracted in the heading frame.

        Args:
            lines: Lines of the levelled scan (:meth:`features`).
            corners: Their corners.
            yaw_imu: As in :meth:`update`.
            ends: The lines' open ends (:meth:`open_ends`), paired with the known walls' ends
                when ``wall_end_gate`` is positive; ``None`` for none.

        Returns:
            The new estimate.

        Raises:
            RuntimeError: Before :meth:`reset`.
            ValueError: For a non-finite ``yaw_imu``.
        """
        if not self._started:
            raise RuntimeError("PlanarLocalizer.update: call reset(pose) with the initial pose first")
        cfg, known = self.config, self.known

        # Heading prediction (gyro) and correction (9.1)-(9.3).
        psi_pred = float(self._pose[2])
        if yaw_imu is not None:
            if not math.isfinite(yaw_imu):
                raise ValueError(f"PlanarLocalizer.update: yaw_imu must be finite, got {yaw_imu}")
            if self._yaw_imu is not None:
                psi_pred += wrap_angle(yaw_imu - self._yaw_imu)
            self._yaw_imu = float(yaw_imu)
        obs = _Observed.build(lines, corners, cfg.model_sigma, ends)
        long_lines = obs.length >= cfg.heading_min_length
        heading_var = math.inf
        psi = psi_pred
        ambiguous = False
        if long_lines.any():
            beta = obs.alpha[long_lines] + math.pi / 2.0  # line directions
            length = obs.length[long_lines]
            dev = angle_remainder(psi_pred + beta, known.wall_angle)
            # Consensus: the deviation agreed on by the greatest length of lines (the longest line
            # alone, as in the thesis, can be a spurious one across pillars or furniture).
            rel = angle_remainder(dev[None, :] - dev[:, None], known.wall_angle)
            support = (np.abs(rel) <= cfg.heading_consensus) @ length
            ref = dev[int(np.argmax(support + 1e-6 * length))]
            # Average about it, so the +-alpha/2 wrap-around does not cancel; others are left out.
            dev = ref + angle_remainder(dev - ref, known.wall_angle)
            inlier = np.abs(dev - ref) <= cfg.heading_consensus
            var_alpha = obs.var_alpha[long_lines][inlier]
            w = 1.0 / (np.maximum(var_alpha, 1e-12) + cfg.heading_model_sigma**2)
            d_psi = -float(np.sum(w * dev[inlier]) / np.sum(w))
            psi = psi_pred + d_psi
            heading_var = float(1.0 / np.sum(w))
            ambiguous = abs(d_psi) > self._max_step

        # Association (9.4)-(9.5) and increment (9.6)-(9.7), about the chosen heading.
        candidates = [psi]
        if ambiguous:
            candidates += [psi - known.wall_angle, psi + known.wall_angle]
        best: tuple[float, FloatArray, _Fix] | None = None
        for cand in candidates:
            position = self._pose[:2].copy()
            fix = _Fix(np.zeros(2), np.zeros((2, 2)), 0, 0, 0.0)
            for it in range(cfg.iterations):
                fix = self._increment(position, cand, obs, refine=it > 0)
                position = position + fix.delta
                if it > 0 and float(np.hypot(fix.delta[0], fix.delta[1])) < cfg.converged:
                    break
            key = (-fix.n_corners - fix.n_walls, fix.cost)
            if best is None or key < (-best[2].n_corners - best[2].n_walls, best[2].cost):
                best = (cand, position, fix)
        assert best is not None
        psi, position, fix = best
        (p, q), (_, r) = fix.info.tolist()
        det = p * r - q * q
        position_valid = _least_eigenvalue(p, q, r) > 1e-9
        cov = np.full((3, 3), 0.0)
        cov[:2, :2] = np.array([[r, -q], [-q, p]]) / det if position_valid else np.diag([math.inf, math.inf])
        cov[2, 2] = heading_var
        information = fix.info if position_valid or fix.partial_info is None else fix.partial_info
        self._pose = np.array([position[0], position[1], wrap_angle(psi)])
        return LocalizationResult(
            pose=self._pose.copy(),
            covariance=cov,
            n_corners_matched=fix.n_corners,
            n_walls_matched=fix.n_walls,
            n_ends_matched=fix.n_ends,
            heading_valid=bool(long_lines.any()) and not ambiguous,
            heading_ambiguous=ambiguous,
            position_valid=position_valid,
            information=np.array(information, dtype=np.float64),
        )

    def _increment(self, position: FloatArray, psi: float, obs: _Observed, refine: bool) -> _Fix:
        """Pair features at ``(position, psi)`` and solve for the position increment.

        The pairing and the weighted least squares of (9.4)-(9.7) are
        :func:`baselines.localization.kernels.increment`; here only the degenerate case (one
        direction observed: move along it, least-norm, and report it unobserved).
        """
        cfg, known = self.config, self.known
        n_rows, degenerate, d0, d1, p, q, r, g0, g1, n_corners, n_walls, n_ends, cost = kernels.increment(
            float(position[0]), float(position[1]), math.cos(psi), math.sin(psi),
            obs.corners, obs.convex, obs.corner_cov, obs.corner_var, known.corners, self._known_convex,
            known.convex is not None, refine, cfg.model_sigma**2, float(cfg.refine_gate),
            float(cfg.corner_gate), int(cfg.min_corners), obs.normals, obs.ends, obs.line_var,
            *self._wall_arrays, math.cos(cfg.wall_angle_gate), float(cfg.wall_gate),
            obs.end_points, obs.end_var, float(cfg.wall_end_gate),
        )  # fmt: skip
        if not n_rows:
            return _Fix(np.zeros(2), np.zeros((2, 2)), 0, 0, 0.0)
        if degenerate:
            normal = np.array([[p, q], [q, r]])
            # The kernel's degeneracy threshold as pinv's cut-off, so that rounding in the unobserved
            # direction (a relative eigenvalue of ~1e-16) is not inverted into a move along the walls.
            delta = np.linalg.pinv(normal, rcond=1e-9) @ np.array([g0, g1])
            return _Fix(delta, np.zeros((2, 2)), n_corners, n_walls, cost, normal, n_ends)
        return _Fix(np.array([d0, d1]), np.array([[p, q], [q, r]]), n_corners, n_walls, cost, None, n_ends)


def _least_eigenvalue(p: float, q: float, r: float) -> float:
    """Least eigenvalue of the symmetric matrix ``[[p, q], [q, r]]``."""
    return 0.5 * (p + r) - math.hypot(0.5 * (p - r), q)


@dataclass(frozen=True)
class _Observed:
    """One scan's features as arrays, heading frame."""

    corners: FloatArray  # (k, 2)
    convex: NDArray[np.bool_]  # (k,)
    corner_var: FloatArray  # (k,) position variance per axis [m^2]
    corner_cov: FloatArray  # (k, 2, 2) [m^2]
    alpha: FloatArray  # (L,) normal angles [rad]
    normals: FloatArray  # (L, 2)
    r: FloatArray  # (L,)
    ends: FloatArray  # (L, 2, 2)
    length: FloatArray  # (L,) [m]
    var_alpha: FloatArray  # (L,) [rad^2]
    line_var: FloatArray  # (L,) [m^2]
    end_points: FloatArray  # (L, 2, 2) open ends [m]
    end_var: FloatArray  # (L, 2) their variance along the line [m^2], inf where closed

    @staticmethod
    def build(
        lines: list[LineSegment],
        corners: list[Corner],
        model_sigma: float,
        open_ends: tuple[FloatArray, FloatArray] | None = None,
    ) -> _Observed:
        k, n = len(corners), len(lines)
        if open_ends is None:
            end_points, end_var = np.zeros((n, 2, 2)), np.full((n, 2), math.inf)
        else:
            end_points = np.ascontiguousarray(open_ends[0], dtype=np.float64).reshape(n, 2, 2)
            end_var = np.ascontiguousarray(open_ends[1], dtype=np.float64).reshape(n, 2) + model_sigma**2
        corner_cov = np.array([c.covariance for c in corners]).reshape(k, 2, 2)
        alpha = np.array([ln.alpha for ln in lines], dtype=np.float64)
        line_cov = np.array([ln.covariance for ln in lines]).reshape(n, 2, 2)
        ends = np.array([ln.end_points for ln in lines]).reshape(n, 2, 2)
        span = ends[:, 1] - ends[:, 0]
        return _Observed(
            corners=np.array([c.position for c in corners]).reshape(k, 2),
            convex=np.array([c.convex for c in corners], dtype=bool),
            corner_var=0.5 * (corner_cov[:, 0, 0] + corner_cov[:, 1, 1]) + model_sigma**2,
            corner_cov=corner_cov,
            alpha=alpha,
            normals=np.column_stack([np.cos(alpha), np.sin(alpha)]),
            r=np.array([ln.r for ln in lines], dtype=np.float64),
            ends=ends,
            length=np.hypot(span[:, 0], span[:, 1]),
            var_alpha=line_cov[:, 0, 0],
            line_var=line_cov[:, 1, 1] + model_sigma**2,
            end_points=end_points,
            end_var=end_var,
        )
