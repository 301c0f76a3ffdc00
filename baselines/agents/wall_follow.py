"""Wall following on the laser and the IMU (thesis sections 4.7 and 7.2).

The vehicle keeps the wall on its left at a set distance (1.4 m, section 4.7) and flies along it at
a set speed, turning at walls ahead and going round protruding corners and pillars with no map
and no position (chapter 7: "only relies on local laser scanner measurements").

Guidance, each scan, in the level heading frame (x forward, y right):

- the potential field of chapter 7 with the planner of :mod:`baselines.planning`
  (:class:`~baselines.planning.WallFollowingPlanner`, (7.1)-(7.3) with (7.4)) gives the direction
  of travel: the attraction of the virtual target ahead on the wall's side minus the repulsion of
  every return;
- the distance to the followed structure is held with the local-wall reference of (4.65)-(4.67)
  (:func:`baselines.control.reference.wall_following_reference`):
  the returns on the wall's side nearest to the vehicle (a soft minimum over the left and front
  sector, which is the wall beside, the wall ahead at a corner, or the corner point when going
  round it) give the distance ``d`` and its direction ``n``; the position reference is
  ``(d - r) n`` (``r`` = 1.4 m) and the velocity reference ``v_R t`` along the structure,
  ``t`` being ``n`` turned towards the direction of travel;
- the heading follows the direction of travel.

Steps in the followed wall (a cabinet standing 0.5 m out of it, a window's far jamb, a protruding
corner) are met only when the vehicle is beside them, and the outer loop (4.63, about 0.76 rad/s)
then lags the step: in the warehouse fixture (``tests/baselines/plans/warehouse_l.yaml``, seed 0)
the coaxial comes within 1.14 m of the cabinet's corner and swings 0.26 m wide past its end,
measured against the cabinet front. ``lookahead`` meets the steps earlier but costs more in the
packaged hall, so it is off.

In a passage narrower than twice the set distance (a door, a pillar nearer than 2.8 m to the
wall, a narrow corridor) the distance cannot be held from both sides, and the vehicle holds the
middle: with the nearest structure on the other side (20-160 deg off the heading, the same soft
minimum) at ``d_o``, the held distance is ``min(r, (d + d_o) / 2)`` (``squeeze``; continuous,
and the thesis's ``r`` wherever the passage is wide enough). Holding ``r`` from the followed side
alone, it passed a generated plan's 1.95 m door 0.49 m from the far jamb and a pillar 1.2 m from
the wall 0.77 m off (``bench/wallfollow_variety.py``).

Openings. Section 7.2 gives the planner for rooms enclosed by vertical walls and treats every
return as an obstacle; it has no rule for a door or a window (section 2.1 only sizes the
vehicle to fit one, 1-1.5 m). Left so, a 1.95 m door in the wall ahead of ``generated_1`` drew
the follower through it, 0.7 m from both jambs, where the structure on its left turned. The
rule here is the set distance's (section 4.7): an opening in a straight wall narrower than
``2 r`` (``min_opening``), through which ``r`` cannot be held from both jambs, is taken for wall
by the guidance (:func:`close_openings`) wherever the wall is, ahead or the followed one; a
wider one is open, and the follower goes through an opening in the followed wall round its
jamb, as round any protruding corner. The scan match keeps the raw returns, and so does the
potential field (it steers only far from every structure).

Passages. A piece of furniture or a pillar standing 1.6-2 m from the wall (generated furniture
keeps 1.6 m) leaves a passage narrower than ``2 r`` that is no opening of one wall line, so the
openings rule leaves it open, and the follower held its middle (``squeeze``), 0.8-1.0 m from
both, where the route of ``bench/wallfollow_variety.py`` (the free space eroded by ``r``) goes
round the piece's far side at ``r``. The same reading as the openings': a passage through which
``r`` cannot be held from both sides is structure (:func:`bridge_passages`, ``min_passage``).
Its narrowest cross-sections are the pairs of returns on two structures (split where consecutive
returns jump) that are each other's nearest, less than ``2 r`` apart; each is bridged by the arc
of radius ``r`` through both ends that bulges away from the vehicle, the boundary of the
structure closed by a disc of radius ``r`` (the one the route's erosion rolls) seen from the
vehicle's side. Followed at ``r``, the bridges give the route round the piece. Where the vehicle
is in such a passage already (the nearest structure abeam on both sides, 45-135 deg off the
heading, nearer together than ``2 r``: a narrow corridor it started in) nothing is bridged, and
it holds the middle as before. Abeam only: with ``squeeze``'s 20-160 deg a pillar ahead at the
mouth of a 2.2 m passage (``furnished_corner_6``) put the vehicle turning there "in" it, the
bridge went and the quadrotor flew into the passage and stayed in the pocket behind it. A door
narrower than ``2 r`` is closed by the openings rule first and is not bridged again; a wider
one, and a piece 2.8 m or more from the wall (the packaged hall's pillars stand 3 m and more
from every wall and 5.4 m from each other), are left as they are.

A passage as wide as ``2 r``. Each scan decides the in-passage question alone, and where the
structure abeam is ``2 r`` apart within the range noise, the answer flips from scan to scan:
``generated_5``'s 0.5 m crate stands 2.8 m from the wall the coaxial follows, and there (reset
seed 0, gusts 0.5 m/s) the decision changed 121 times in 60 s, bridges came and went 264 times
(a bridge laid from inside the gap is nearly a half circle round the vehicle), and the follower
turned on the spot by the crate for the rest of the episode. ``passage_leave_margin``
(hysteresis: the decision kept until the width exceeds ``min_passage`` plus it) and
``passage_enter_margin`` (taken only below ``min_passage`` less it) make it a Schmitt trigger;
with a leave margin of 0.2 m the decision changed 8 times there, and the follower went on round
the crate and closed its loop at 54.8 s (``bench/wallfollow_variety.py``). Held ``r`` off a
bridge, the vehicle is at most at the closing disc's centre, and from there a piece's near
corner is 45-70 deg off the heading for a passage 2.0-2.6 m wide, inside the abeam sector: in
``generated_600`` the in-passage rule dropped the bridges there and the follower went into the
passage. ``bridges_hold_passage`` does not enter the in-passage state on a scan after one that
laid bridges. Both are off by default: across the variety sets they lost on other plans
(``docs/evaluation.md``, "A passage as wide as twice the set distance").

Normals. The scan match is point-to-line: each reference return's normal is fitted to
``normal_neighbours`` consecutive returns. The UTM-30LX's beams are 0.25 deg apart, so at
``d`` metres ``m`` of them span ``0.0044 (m - 1) d``: 7 span 4-8 cm at 1.5-3 m against the
range noise's 30 mm, so the normals were noise, and in a small room, where every return is
that near, the matches were biased with a confident information: in ``generated_4``'s
3.1 x 6.2 m room (coaxial, reset seed 1) the first match after the start, the vehicle turning
on the spot, measured 0.086 m of translation, and while it sped up they measured none of the
0.15-0.46 m it flew, so the filter's velocity lagged (-0.20 against a true 0.09 m/s at 4 s,
0.30 against 0.97 at 6 s). Against ``info["state"]`` (a diagnostic, not the agent) the
matches' error was 0.11 m RMS along the heading with 7 neighbours, 0.006 m with 31 (and
``max_line_spread`` 0.1: over 31 noisy returns a wall spreads more); in the packaged hall
0.008 and 0.007 m. 31 span 20-40 cm at 1.5-3 m.

Velocity, needed by the controllers, comes from the chapter-6 Kalman filter
(:class:`~baselines.estimation.kalman.NedKalmanFilter`, (6.23)-(6.31)) driven by the IMU acceleration
and updated by laser odometry: each scan registered against a keyframe by the chapter-6 ICP
(:class:`~baselines.odometry.icp.Icp`, point-to-line, section 6.2), fused only in the directions the
scene constrains. Where ICP reports the problem degenerate (section 6.2.1: beside a single wall,
along a corridor) the direction along it is dropped, a projected update across it instead of a
full position fix. Heading changes come from the gyros (4.2), corrected by the scan matches'
turns (below); height from the barometer (6.22) in the same filter.

Heading. Integrated, a yaw-rate bias turns the whole odometry frame: the ArduIMU's, drawn per
seed (about -0.010 rad/s on reset seed 0 of ``CoaxialWallFollow-v0``), took the coaxial's
laser odometry 0.075-0.154 m off per metre flown in ``bench/wallfollow_variety.py`` (seed 0),
its heading 0.26 rad off after 25 s in the hall. Each keyframe's last match measures the turn
over its 0.5 s, which the gyros should have integrated; the difference is the bias times the
interval plus the match's error. A scalar Kalman filter on the bias takes it, and the heading
takes the share of it the gyros' uncertainty has (:meth:`_correct_heading`, ``scan_heading``).
Where the match is degenerate (one wall) it is left out. The scan is compared with the gyro
heading at the middle of its sweep: the step that reads a scan has the IMU's sample 7-23 ms
after that middle (the UTM-30LX sweeps for 18.75 ms, scans come every 24-28 ms and the agent
steps at 50 Hz), a lag that changes from scan to scan, so a heading read at the step is off by
the turn rate times the lag's change. Turning at
0.5 rad/s that was 0.008-0.012 rad a keyframe, taken for a yaw-rate bias of 0.02 rad/s (the
quadrotor holding ``look_angle`` from the start of the packaged hall: heading 0.19 rad off after
8 s, 0.195 m of odometry drift per metre). The gyro turn is now taken between the sweeps' middles
(``scan_time``): 0.003 rad, the heading within 0.012 rad. Three keyframe turns in a row gated out
as mismatches reset the bias's uncertainty to its initial one, so that a wrong bias cannot lock
itself in (every later match gated against it).

Under the scan plane. The quadrotor's laser scans 0.1 m above its CG; its body reaches 0.175 m
below it, so a crate whose top is between (0.825-1.1 m at the 1 m flight height) is invisible to
the planar laser and in its way: in ``bench/wallfollow_variety.py`` ``generated_5``'s 1.0 m crate
stands 1.6 m out of the wall, and the quadrotor hit it, passing 0.2 m inside the crate's edge.
With the vertical laser of section 9.2.2 (``height_laser``; ``quadrotor-wallfollow-sensors`` asks
the environment for it) its returns in the body's height band (from the main scan plane down to
the body's bottom plus 0.05 m), ahead of the wall the main laser sees, are kept in the odometry
frame with their height above the floor (:mod:`baselines.agents.low_obstacles`), since the
vertical plane sees only along the heading. Whatever of them lies within ``CLIMB_RADIUS``
(1.5 m) is climbed over: the height held is its top plus ``climb_clearance`` (the body's
0.175 m and 0.15 m), at most 0.5 m above the set height, and the set height again once it is
out of reach. Everything in the band is at most 0.1 m above the CG, so a climb of 0.43 m at most
clears it, where a detour round it (tried first, the returns given to the guidance as
structure) took the follower round tables the body would have cleared by 2-5 cm, as far as
0.6 m off the route. A crate beside the path would never cross the plane, so the heading is
held ``look_angle`` (20 deg) to the open side of the travel: the plane then sweeps the strip the
body crosses and meets a 0.5 m box on the path 1.4 m before it, and one whose near side is
0.43 m (the body's radius) to the side 2.6 m before it. Generated furniture stands at least
1.6 m from the walls (``generate_floor_plan``), so on the open side. The guidance is the same in
the travel frame; its references are turned into the heading frame. The coaxial's laser is
0.1 m below its CG, under its body's bottom: it sees all it can hit.

With a hobby AHRS (the coaxial helicopter's ArduIMU, ``thrust_tilt``) the reported roll and pitch
lean by 0.01-0.03 rad; the inner loop holds the *reported* angle at its command, so a lean is a
steady acceleration ``g delta`` that the outer loop (4.63), which has no integral, balances only
with a distance error (seed 1 of ``CoaxialWallFollow-v0`` leans 0.023 rad in roll and flew 0.25 m
too far from the wall), and it biases the filter's velocity. As in the corner-hover estimator
(:mod:`baselines.estimation.wall_state`), the filter then takes the thrust-only acceleration as
its input with an acceleration-bias state that the scan matches make observable, and the roll and
pitch given to the controller are corrected by that bias over the thrust, ``phi + b_y / T``,
``theta - b_x / T``; the bias, a lean fixed in the body, turns with the heading.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numba
import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2

from baselines.agents import envinfo
from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.agents.low_obstacles import LowObstacleMemory, level_body_points, low_returns
from baselines.control.reference import wall_following_reference
from baselines.control.stick import StickController
from baselines.estimation.fast_walls import ScanLeveller
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.estimation.position_velocity import baro_height
from baselines.estimation.samples import new_sample
from baselines.estimation.tilt import TiltFilter
from baselines.geometry import LaserGeometry, Line, wrap_angle
from baselines.odometry.icp import Icp, IcpConfig, relative
from uav_envs.frames import GRAVITY, FloatArray

#: Margin below the body's bottom of the height band in which the vertical laser's returns are
#: obstacles [m] (module docstring, "Under the scan plane"): a table top 0.25 m below the
#: quadrotor's CG (0.075 m below its body) is left out, a crate top 0.2 m below it is taken.
LOW_MARGIN = 0.05
#: Margin between the body's bottom and the top of an obstacle under it when climbing over it [m].
CLIMB_MARGIN = 0.15
#: Obstacles under the scan plane within this horizontal distance are climbed over [m]: the
#: quadrotor's radius (0.43 m) and about a metre flown while the height loop climbs.
CLIMB_RADIUS = 1.5
#: The highest climb above the set height [m] (the band reaches 0.1 m above the quadrotor's CG:
#: 0.43 m at most is asked for).
MAX_CLIMB = 0.5
#: The heading's turn to the open side with the vertical laser (``look_angle``) [rad]: its plane then
#: meets a box 0.5 m deep whose near side is on the path 1.4 m before it, and one whose near side
#: is 0.43 m (the quadrotor's radius) beside the path 2.6 m before it.
LOOK_ANGLE = math.radians(20.0)
#: Bearings of the other side's returns for :meth:`WallFollowAgent._held_distance`, as
#: ``nearest_structure`` takes them for that side: 20-160 deg off the heading [rad].
_OTHER_SECTOR = (-2.8, -0.35)
#: Bearings of a side's returns for :meth:`WallFollowAgent._in_passage`, as ``nearest_structure``
#: takes them for the left: 45-135 deg off the heading [rad].
_ABEAM_SECTOR = (-0.75 * math.pi, -0.25 * math.pi)
#: Chi-square gate of an odometry fix with ``m`` directions: the probability of 4 sigma in one.
_GATE_PROBABILITY = float(chi2.cdf(16.0, 1))
#: Its chi-square quantile for a fix of one and of two directions (scipy's ppf costs ~0.1 ms a call).
_GATE_THRESHOLD = {m: float(chi2.ppf(_GATE_PROBABILITY, m)) for m in (1, 2)}


def rot2(angle: float) -> FloatArray:
    """2-D rotation by ``angle`` [rad] in the ``(x, y)`` plane, shape ``(2, 2)``."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _clip(x: float, low: float, high: float) -> float:
    """``float(numpy.clip(x, low, high))`` of a scalar, without the array call (NaN stays NaN)."""
    return float(min(max(x, low), high))


def nearest_structure(
    points: ArrayLike, side: str = "left", sector: tuple[float, float] = (-2.8, 0.35), softness: float = 0.15
) -> tuple[float, FloatArray] | None:
    """Distance and unit direction of the nearest structure on the followed side.

    A soft minimum: returns within ``0.6 m`` of the nearest one are weighted by
    ``exp(-(r - r_min) / softness)``, so that at a corner the direction turns smoothly from the
    wall beside to the wall ahead.

    Args:
        points: Levelled returns, heading frame ``(x, y)`` [m], shape ``(k, 2)``.
        side: ``"left"`` or ``"right"``; for ``"right"`` the sector is mirrored.
        sector: Bearings considered for the left side, ``(low, high)`` [rad] (``atan2(y, x)``).
        softness: Length scale of the soft minimum [m].

    Returns:
        ``(d, n)`` with ``d`` [m] and ``n`` (2,) the unit vector towards the structure, or ``None``
        without returns in the sector.
    """
    p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    if side not in ("left", "right"):
        raise AgentError(f"side must be 'left' or 'right', got {side!r}")
    sign = -1.0 if side == "right" else 1.0
    found, d, nx, ny = _nearest_structure(p, sign, float(sector[0]), float(sector[1]), float(softness))
    if not found:
        return None
    return d, np.array([nx, ny])


@numba.njit(cache=True, nogil=True)
def _nearest_structure(p, sign, low, high, softness):  # pragma: no cover - compiled
    """:func:`nearest_structure` as loops: ``(found, d, n_x, n_y)``, ``sign`` -1 mirroring for the right."""
    k = p.shape[0]
    xs = np.empty(k)
    ys = np.empty(k)
    rs = np.empty(k)
    kept = 0
    r_min = math.inf
    for i in range(k):
        x, y = p[i, 0], sign * p[i, 1]
        r = math.hypot(x, y)
        if r > 0.05:
            b = math.atan2(y, x)
            if b >= low and b <= high:
                xs[kept], ys[kept], rs[kept] = x, y, r
                kept += 1
                r_min = min(r_min, r)
    if kept == 0:
        return False, 0.0, 0.0, 0.0
    # The soft minimum over the returns within 0.6 m of the nearest one.
    nx = ny = sw = 0.0
    for i in range(kept):
        r = rs[i]
        if r < r_min + 0.6:
            w = math.exp(-(r - r_min) / softness)
            rs[i] = w
            nx += w * (xs[i] / r)
            ny += w * (ys[i] / r)
            sw += w
        else:
            rs[i] = 0.0
    norm = max(math.hypot(nx, ny), 1e-9)
    nx, ny = nx / norm, ny / norm
    # Distance along n (the perpendicular distance for a straight wall, whatever the bearings).
    sd = 0.0
    for i in range(kept):
        if rs[i] > 0.0:
            sd += rs[i] * (xs[i] * nx + ys[i] * ny)
    return True, sd / sw, nx, sign * ny


@numba.njit(cache=True, nogil=True)
def _repulsion(ranges, cos_a, sin_a, angle_ok, min_range, max_range, sigma_2):  # pragma: no cover - compiled
    """``F_rep`` of (7.3) over the valid returns, as ``repulsive_force(scan_points(...), sigma_2)``."""
    fx = fy = 0.0
    k = 0
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if not (angle_ok[i] and math.isfinite(r) and r > min_range and r < max_range):
            continue
        k += 1
        x, y = r * cos_a[i], r * sin_a[i]
        dist = math.hypot(x, y)
        if dist > 0.0:
            w = math.exp(-(dist**2) / (2.0 * sigma_2**2)) / dist
            fx += w * x
            fy += w * y
    if k == 0:
        return 0.0, 0.0
    return fx / (sigma_2 * k), fy / (sigma_2 * k)


@numba.njit(cache=True, nogil=True)
def _eigh(m):  # pragma: no cover - compiled
    """``numpy.linalg.eigh`` of a symmetric matrix, compiled (the same LAPACK routine as numpy's)."""
    return np.linalg.eigh(m)


@numba.njit(cache=True, nogil=True)
def _nearest_ahead(points, half_width=0.5):  # pragma: no cover - compiled
    """Smallest ``x`` [m] of the returns ahead (``x > 0``, ``|y| < half_width`` m); ``inf`` without any."""
    best = math.inf
    for i in range(points.shape[0]):
        if points[i, 0] > 0.0 and abs(points[i, 1]) < half_width:
            best = min(best, points[i, 0])
    return best


def close_openings(
    points: ArrayLike,
    max_width: float,
    min_width: float = 0.3,
    fit_length: float = 0.5,
    tolerance: float = 0.12,
    step: float = 0.05,
    skip: float = 0.3,
) -> FloatArray:
    """The returns with every opening in a straight wall narrower than ``max_width`` closed.

    An opening (a door, a window at the scan height) is a gap in a wall line: the return ``P_i``
    at one jamb, where the scan leaves the wall (the next return is more than ``min_width`` away,
    through the opening or nowhere), and a later return ``P_j`` at the other jamb, with the wall
    on both sides straight and on one line (a least-squares line through the returns within
    ``fit_length`` before ``P_i`` and after ``P_j``, each within ``tolerance`` of it, ``P_j``
    within ``tolerance`` of the first line and further along it) and every return between
    them beyond that line (seen through the opening). Where ``min_width <= |P_j - P_i| <
    max_width`` the returns between are moved onto the segment ``P_i P_j`` along their rays and
    points ``step`` apart are added on it, so the opening reads as wall.

    Gaps that are not in one wall line (a pillar standing off a wall, the shadow behind a box,
    the mouth of a corridor seen from the side) are left as they are.

    Args:
        points: Levelled returns in beam order, heading frame ``(x, y)`` [m], shape ``(k, 2)``.
        max_width: Openings narrower than this are closed [m].
        min_width: Gaps narrower than this are not openings [m].
        fit_length: Length of wall on each side the lines are fitted to [m] (or half of it,
            where the full length is not straight: a short piece between a door and a corner).
        tolerance: Straightness and collinearity tolerance [m] (a few range-noise sigmas).
        step: Spacing of the added points [m].
        skip: The wall line before ``P_i`` is fitted from this far back [m]: seen from within
            the opening's width, ``P_i`` is the far edge of the jamb's reveal, up to a wall's
            thickness off the face, and the opening is closed from the reveal's corner on the
            face.

    Returns:
        The returns (shape ``(k + a, 2)``): the ``k`` given ones, those seen through a closed
        opening moved onto it, then the ``a`` points added on the closed openings.
    """
    p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    if not (0.0 < min_width <= max_width and fit_length > 0.0 and tolerance > 0.0 and step > 0.0):
        raise AgentError(
            f"close_openings: need 0 < min_width <= max_width and positive fit_length, tolerance, step; "
            f"got {min_width}, {max_width}, {fit_length}, {tolerance}, {step}"
        )
    out, extra = _close_openings(
        p, float(max_width), float(min_width), float(fit_length), float(tolerance), float(step), float(skip)
    )
    return np.asarray(out) if extra.shape[0] == 0 else np.vstack([out, extra])


@numba.njit(cache=True, nogil=True)
def _line_fit(p, first, last):  # pragma: no cover - compiled
    """Least-squares line through ``p[first..last]``: ``(cx, cy, ux, uy, largest distance)``."""
    n = last - first + 1
    cx = cy = 0.0
    for m in range(first, last + 1):
        cx += p[m, 0]
        cy += p[m, 1]
    cx /= n
    cy /= n
    sxx = sxy = syy = 0.0
    for m in range(first, last + 1):
        dx, dy = p[m, 0] - cx, p[m, 1] - cy
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    ux, uy = math.cos(angle), math.sin(angle)
    worst = 0.0
    for m in range(first, last + 1):
        worst = max(worst, abs((p[m, 0] - cx) * uy - (p[m, 1] - cy) * ux))
    return cx, cy, ux, uy, worst


@numba.njit(cache=True, nogil=True)
def _dist(p, m, n):  # pragma: no cover - compiled
    """Distance between returns ``m`` and ``n`` of ``p`` [m]."""
    return math.hypot(p[m, 0] - p[n, 0], p[m, 1] - p[n, 1])


@numba.njit(cache=True, nogil=True)
def _close_openings(
    p, max_width, min_width, fit_length, tolerance, step, skip
):  # pragma: no cover - compiled
    """:func:`close_openings` as loops: ``(points, added points)``."""
    k = p.shape[0]
    out = p.copy()
    extra = np.empty((0, 2))
    added = []
    i = 1
    while i < k - 1:
        gx, gy = p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1]
        if math.hypot(gx, gy) < min_width:
            i += 1
            continue
        # The wall before the jamb: the returns from ``skip`` to ``skip + fit_length`` back from
        # P_i along the scan (P_i may be the far edge of the jamb's reveal, a wall's thickness
        # off the wall's face, which the first ``skip`` leaves out).
        end = i
        while end > 0 and _dist(p, end - 1, i) < skip and _dist(p, end - 1, end) < min_width:
            end -= 1
        # The full fit_length of wall, or half of it (a short piece between a door and a corner).
        ok = False
        cx = cy = ux = uy = 0.0
        for length in (fit_length, 0.5 * fit_length):
            first = end
            while (
                first > 0
                and _dist(p, first - 1, i) < skip + length
                and _dist(p, first - 1, first) < min_width
            ):
                first -= 1
            if end - first >= 5:
                cx, cy, ux, uy, worst = _line_fit(p, first, end)
                if worst <= tolerance:
                    ok = True
                    break
        if not ok:
            i += 1
            continue
        # u along the wall towards the opening; the sensor's side of the line; the jamb's corner
        # A, the last return on the line.
        if (p[i, 0] - cx) * ux + (p[i, 1] - cy) * uy < 0.0:
            ux, uy = -ux, -uy
        side0 = (0.0 - cx) * uy - (0.0 - cy) * ux
        a = i
        while a > end and abs((p[a, 0] - cx) * uy - (p[a, 1] - cy) * ux) > tolerance:
            a -= 1
        found = -1
        for j in range(i + 1, k):
            sj = (p[j, 0] - cx) * uy - (p[j, 1] - cy) * ux
            if sj * side0 > 0.0 and abs(sj) > tolerance:
                break  # a return in front of the wall line: not an opening
            along = (p[j, 0] - p[a, 0]) * ux + (p[j, 1] - p[a, 1]) * uy
            width = math.hypot(p[j, 0] - p[a, 0], p[j, 1] - p[a, 1])
            if abs(sj) <= tolerance and along >= min_width:
                if width < max_width:
                    found = j
                break  # the first return back on the line is the other jamb
        if found < 0:
            i += 1
            continue
        j = found
        # The wall after the other jamb, as before the first: from ``skip`` on (P_j may be its
        # reveal's far edge), its corner B the first return on that wall's line.
        start = j
        while start < k - 1 and _dist(p, start + 1, j) < skip and _dist(p, start + 1, start) < min_width:
            start += 1
        ok = False
        dx2 = dy2 = vx = vy = 0.0
        for length in (fit_length, 0.5 * fit_length):
            last = start
            while (
                last < k - 1
                and _dist(p, last + 1, j) < skip + length
                and _dist(p, last + 1, last) < min_width
            ):
                last += 1
            if last - start >= 5:
                dx2, dy2, vx, vy, worst_j = _line_fit(p, start, last)
                if worst_j <= tolerance and abs(ux * vy - uy * vx) <= 0.2:  # straight and parallel
                    ok = True
                    break
        if not ok:
            i += 1
            continue
        b = j
        while b < start and abs((p[b, 0] - dx2) * vy - (p[b, 1] - dy2) * vx) > tolerance:
            b += 1
        if abs((p[b, 0] - cx) * uy - (p[b, 1] - cy) * ux) > 2.0 * tolerance or _dist(p, a, b) >= max_width:
            i += 1
            continue  # not on one line, or wider than the limit between the corners
        j = b
        # Close it: the returns between onto the segment along their rays, and points on it.
        ax, ay = p[a, 0], p[a, 1]
        dx, dy = p[j, 0] - ax, p[j, 1] - ay
        for m in range(a + 1, j):
            rx, ry = p[m, 0], p[m, 1]
            den = rx * dy - ry * dx
            if abs(den) > 1e-12:
                t = (ax * dy - ay * dx) / den  # the ray's parameter at the segment's line
                if 0.0 < t < 1.0:
                    out[m, 0], out[m, 1] = t * rx, t * ry
        width = math.hypot(dx, dy)
        n = int(width / step)
        for q in range(1, n + 1):
            f = q * step / width
            if f < 1.0:
                added.append((ax + f * dx, ay + f * dy))
        i = j
    if len(added) > 0:
        extra = np.empty((len(added), 2))
        for q in range(len(added)):
            extra[q, 0], extra[q, 1] = added[q]
    return out, extra


#: Returns farther than this from the vehicle are not bridged from (:func:`bridge_passages`) [m]:
#: the guidance reacts to structure within the set distance plus the slow-down distance (2.9 m).
BRIDGE_REACH = 4.0


def bridge_passages(
    points: ArrayLike,
    max_width: float,
    reach: float = BRIDGE_REACH,
    min_jump: float = 0.3,
    tolerance: float = 0.02,
    step: float = 0.1,
    stride: int = 3,
) -> FloatArray:
    """Points that bridge every passage between two structures narrower than ``max_width``.

    The returns, in beam order, split into structures where two consecutive ones are more than
    ``min_jump`` apart (a piece of furniture, a pillar and the wall behind it are seen apart:
    the scan looks past the piece's edge into the gap). A passage's narrowest cross-sections
    are the pairs ``(P_b, P_q)`` of returns on two structures that are each other's nearest:
    ``P_q`` the return nearest to ``P_b`` on any other structure, and ``P_b`` within
    ``tolerance`` of the return nearest to ``P_q`` on ``P_b``'s structure. Where
    ``|P_b - P_q| < max_width``, and the segment between them crosses the scan's field of view
    (not the sector behind the vehicle, which it does not see), the pair is bridged by points
    ``step`` apart on the arc of radius ``max_width / 2`` through both that bulges away from
    the vehicle: the boundary, seen from the vehicle, of the structure closed by that disc (the
    disc the route's erosion rolls cannot enter the passage). A box 1.8 m from a wall is bridged
    along the face it turns to the wall, and not by the fan of longer segments from the wall
    to its corner, which the disc reaches.

    Args:
        points: Levelled returns in beam order, heading frame ``(x, y)`` [m], shape ``(k, 2)``.
        max_width: Passages narrower than this are bridged [m].
        reach: Only returns nearer than this to the vehicle are bridged from [m] (their partners
            may be up to ``max_width`` farther).
        min_jump: Consecutive returns farther apart than this belong to two structures [m];
            passages narrower are not bridged.
        tolerance: The slack of "each other's nearest" [m]. A wall return ``s`` along the wall
            from the foot of a box corner ``g`` away is ``s^2 / 2 g`` farther from the corner
            than the foot: within 0.02 m where ``s < 0.27`` m at 1.8 m, so the bridges fan
            little round the passage's mouth, and of the pairs across a passage under 30 mm
            of range noise enough are taken.
        step: Spacing of the points laid on a bridge [m].
        stride: Every ``stride``-th return is bridged from and searched, the nearest one then
            refined among its neighbours (0.25 deg beams: 5 cm apart at 4 m with 3).

    Returns:
        The bridges' points ``(a, 2)`` [m], heading frame (``a = 0`` where nothing is bridged).
    """
    p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    if not (
        0.0 < min_jump <= max_width and reach > 0.0 and tolerance >= 0.0 and step > 0.0 and int(stride) >= 1
    ):
        raise AgentError(
            "bridge_passages: need 0 < min_jump <= max_width, reach > 0, tolerance >= 0, step > 0 and "
            f"stride >= 1; got {min_jump}, {max_width}, {reach}, {tolerance}, {step}, {stride}"
        )
    out = _bridge_passages(
        p, float(max_width), float(reach), float(min_jump), float(tolerance), float(step), int(stride)
    )
    return np.asarray(out)


@numba.njit(cache=True, nogil=True)
def _bridge_passages(p, max_width, reach, min_jump, tolerance, step, stride):  # pragma: no cover - compiled
    """:func:`bridge_passages` as loops: every ``stride``-th return searched, the best refined."""
    k = p.shape[0]
    out = np.empty((0, 2))
    if k == 0:
        return out
    label = np.zeros(k, dtype=np.int64)
    for i in range(1, k):
        label[i] = label[i - 1] + (1 if _dist(p, i, i - 1) > min_jump else 0)
    first = np.zeros(label[k - 1] + 1, dtype=np.int64)
    last = np.zeros_like(first)
    for i in range(k - 1, -1, -1):
        first[label[i]] = i
    for i in range(k):
        last[label[i]] = i
    rng = np.empty(k)
    for i in range(k):
        rng[i] = math.hypot(p[i, 0], p[i, 1])
    cand = np.empty(k, dtype=np.int64)  # the returns a bridge may end on
    nc = 0
    for i in range(0, k, stride):
        if rng[i] < reach + max_width:
            cand[nc] = i
            nc += 1
    w2 = max_width * max_width
    added = []
    for b in range(0, k, stride):
        if rng[b] >= reach:
            continue
        bx, by, lb = p[b, 0], p[b, 1], label[b]
        # The nearest return on another structure: every stride-th, then its neighbours.
        best, q = w2, -1
        for c in range(nc):
            j = cand[c]
            if label[j] != lb and abs(rng[j] - rng[b]) < max_width:
                d2 = (p[j, 0] - bx) ** 2 + (p[j, 1] - by) ** 2
                if d2 < best:
                    best, q = d2, j
        if q < 0:
            continue
        q0 = q
        for j in range(max(first[label[q0]], q0 - stride), min(last[label[q0]], q0 + stride) + 1):
            d2 = (p[j, 0] - bx) ** 2 + (p[j, 1] - by) ** 2
            if d2 < best:
                best, q = d2, j
        width = math.sqrt(best)
        if width < min_jump:
            continue
        # Only a passage the scan looks into: a bridge behind the vehicle, between the two ends
        # of the scan, would close the sector it does not see.
        if abs(math.atan2(p[q, 1], p[q, 0]) - math.atan2(by, bx)) >= math.pi:
            continue
        # P_b must be (within the tolerance) the nearest return to P_q on its own structure.
        qx, qy = p[q, 0], p[q, 1]
        own, m_best = best, b
        for m in range(first[lb], last[lb] + 1, stride):
            d2 = (p[m, 0] - qx) ** 2 + (p[m, 1] - qy) ** 2
            if d2 < own:
                own, m_best = d2, m
        for m in range(max(first[lb], m_best - stride), min(last[lb], m_best + stride) + 1):
            own = min(own, (p[m, 0] - qx) ** 2 + (p[m, 1] - qy) ** 2)
        if math.sqrt(own) < width - tolerance:
            continue
        # The arc of the disc of radius max_width / 2 through both ends whose centre is on the
        # vehicle's side: the boundary of the structure closed by that disc, seen from there.
        half = 0.5 * max_width
        ux, uy = (qx - bx) / width, (qy - by) / width
        nx, ny = -uy, ux
        if (0.0 - bx) * nx + (0.0 - by) * ny < 0.0:
            nx, ny = -nx, -ny
        h = math.sqrt(max(half * half - 0.25 * width * width, 0.0))
        cx, cy = 0.5 * (bx + qx) + h * nx, 0.5 * (by + qy) + h * ny
        a0 = math.atan2(by - cy, bx - cx)
        span = math.atan2(qy - cy, qx - cx) - a0
        span = (span + math.pi) % (2.0 * math.pi) - math.pi  # the arc shorter than a half circle
        n = int(abs(span) * half / step)
        for s in range(1, n + 1):
            a = a0 + span * s / (n + 1)
            added.append((cx + half * math.cos(a), cy + half * math.sin(a)))
    if len(added) > 0:
        out = np.empty((len(added), 2))
        for s in range(len(added)):
            out[s, 0], out[s, 1] = added[s]
    return out


class WallFollowAgent(Agent):
    """Follow the wall on one side at a set distance and speed, on laser, IMU and barometer only.

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        laser: Geometry of the laser.
        p0: Barometer floor pressure [Pa].
        distance: Distance to hold from the wall [m] (1.4 m, section 4.7).
        speed: Speed along the wall [m/s].
        height: Height to hold [m].
        side: ``"left"`` or ``"right"``.
        controller: Stick controller (default: the thesis's of the airframe).
        tilt_filter: Re-filter the IMU's roll and pitch (ArduIMU).
        use_planner: Take the direction of travel from the potential field of chapter 7
            (:class:`~baselines.planning.WallFollowingPlanner`) where the structure is far; with
            ``False`` only the local-wall reference steers.
        hold_time: Time to hover beside the wall before moving off [s].
        ramp_time: Time over which the speed reference ramps up to ``speed`` [s].
        slow_distance: The speed reference falls linearly to 30 % as a wall straight ahead comes
            within ``distance + slow_distance`` [m].
        lookahead: Take the nearest structure from a point this far ahead of the vehicle at the
            set speed (in proportion below it) [m], so that a step in the followed wall (a
            cabinet front, a window's far jamb, a protruding corner) is met earlier. Off by
            default: 0.4 m took the largest error beside the warehouse fixture's cabinet from
            0.26 to 0.15 m (coaxial, seed 0) and 0.24 to 0.21 m (quadrotor, seed 1), but made
            the packaged hall worse (seeds 0-4, 60 s: wall RMS mean 0.039 -> 0.054 m coaxial,
            0.035 -> 0.068 m quadrotor, whose largest error grew to 0.59 m).
        thrust_tilt: Estimate the AHRS's roll and pitch error as an acceleration bias and
            correct the angles by it (see the module docstring); ``None``: with ``tilt_filter``.
        max_tilt_correction: Bound on that correction [rad].
        squeeze: In a passage narrower than twice ``distance`` hold its middle
            (:meth:`_held_distance`); ``False`` holds ``distance`` from the followed side only.
        normal_neighbours: Consecutive returns each reference normal of the scan match is
            fitted to (:attr:`~baselines.odometry.icp.IcpConfig.normal_neighbours`; module
            docstring, "Normals"). 7 before: biased matches in small rooms.
        max_line_spread: Point-to-line pairs whose neighbourhood spreads more than this (minor
            over major variance) are left out (:attr:`~baselines.odometry.icp.IcpConfig.max_line_spread`).
        min_opening: Openings in a straight wall (doors, windows at the scan height) narrower
            than this are taken for wall by the guidance (:func:`close_openings`; module
            docstring, "Openings") [m]; default ``2 * distance``, 0 takes every opening as open.
        min_passage: Passages between two structures (a piece of furniture or a pillar and the
            wall, two pieces) narrower than this are bridged and taken for structure by the
            guidance (:func:`bridge_passages`; module docstring, "Passages") [m], unless the
            vehicle is in one already; default ``2 * distance``, 0 bridges none.
        passage_enter_margin: Hysteresis of the in-passage decision (:meth:`_in_passage`) [m]:
            out of a passage, the vehicle takes itself to be in one where the structure abeam
            on both sides is nearer together than ``min_passage`` less this.
        passage_leave_margin: In a passage, it takes itself to be out of it once that width
            exceeds ``min_passage`` plus this [m] (or a side has nothing abeam). Both 0: each
            scan decides alone, and a passage as wide as ``min_passage`` flips the decision
            from scan to scan on the range noise (module docstring, "Passages").
        bridges_hold_passage: Out of a passage, the vehicle does not take itself to be in one
            on a scan after one that laid bridges: held ``distance`` off a bridge, it is at
            most at the centre of the closing disc, not between the passage's two sides, though
            the piece's near corner is abeam from there (module docstring, "Passages").
        scan_heading: Correct the gyro heading by the scan matches' turns and learn the
            yaw-rate bias from them (:meth:`_correct_heading`).
        height_laser: Geometry of the vertical laser (section 9.2.2, ``obs["height_laser"]``),
            or ``None``: without it, obstacles under the scan plane are not seen (module
            docstring, "Under the scan plane").
        low_band: The body's height band the vertical laser's returns are taken from, as
            ``(top, bottom)`` heights below the CG (``z`` down) [m]: the main scan plane and the
            body's bottom plus a margin (:func:`~baselines.agents.low_obstacles.low_returns`);
            ``None`` or an empty band: the vertical laser is not used for obstacles.
        look_angle: Hold the heading this far to the open side of the direction of travel, so
            that the vertical laser's plane sweeps the strip the body will cross [rad] (module
            docstring, "Under the scan plane"); 0: the heading is the direction of travel.
        climb_clearance: Over an obstacle the vertical laser saw in the band, within
            :data:`CLIMB_RADIUS`, the height held is its top plus this [m] (at most
            :data:`MAX_CLIMB` above ``height``): the body's reach below the CG plus a margin
            (module docstring, "Under the scan plane").
        scan_time: The laser's sweep, first beam to last [s]
            (:attr:`~uav_envs.sensors.laser.LaserSpec.sweep_time`): a scan is taken at the
            middle of its sweep, after its sample time, when its turn is compared with the
            gyros' (module docstring, "Heading").
    """

    measures: ClassVar[Measures] = "sensors"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        laser: LaserGeometry,
        p0: float,
        distance: float = 1.4,
        speed: float = 0.5,
        height: float = 1.0,
        side: str = "left",
        controller: Any = None,
        tilt_filter: bool = False,
        use_planner: bool = True,
        hold_time: float = 0.0,
        ramp_time: float = 2.0,
        slow_distance: float = 1.5,
        lookahead: float = 0.0,
        thrust_tilt: bool | None = None,
        max_tilt_correction: float = 0.06,
        squeeze: bool = True,
        normal_neighbours: int = 31,
        max_line_spread: float = 0.1,
        min_opening: float | None = None,
        min_passage: float | None = None,
        scan_heading: bool = True,
        height_laser: LaserGeometry | None = None,
        low_band: tuple[float, float] | None = None,
        look_angle: float = 0.0,
        scan_time: float = 0.0,
        climb_clearance: float = 0.325,
        passage_enter_margin: float = 0.0,
        passage_leave_margin: float = 0.0,
        bridges_hold_passage: bool = False,
    ) -> None:
        if airframe not in ("quadrotor", "coaxial"):
            raise AgentError(f"unknown airframe {airframe!r}")
        if not (distance > 0.0 and speed >= 0.0 and height > 0.0):
            raise AgentError(
                f"distance and height must be positive, speed >= 0; got {distance}, {speed}, {height}"
            )
        if side not in ("left", "right"):
            raise AgentError(f"side must be 'left' or 'right', got {side!r}")
        if isinstance(normal_neighbours, bool) or not (
            isinstance(normal_neighbours, int) and normal_neighbours >= 3
        ):
            raise AgentError(f"normal_neighbours must be an integer >= 3, got {normal_neighbours!r}")
        if not (0.0 < max_line_spread <= 1.0):
            raise AgentError(f"max_line_spread must be in (0, 1], got {max_line_spread!r}")
        self.airframe = airframe
        self.dt = float(dt)
        self.laser = laser
        self.p0 = float(p0)
        self.distance = float(distance)
        self.speed = float(speed)
        self.height = float(height)
        self.side = side
        self.controller = controller if controller is not None else StickController(airframe, dt)
        self.hold_time = float(hold_time)
        self.ramp_time = float(ramp_time)
        self.slow_distance = float(slow_distance)
        if lookahead < 0.0:
            raise AgentError(f"lookahead must be >= 0 [m], got {lookahead}")
        self.lookahead = float(lookahead)
        self.tilt = TiltFilter(dt) if tilt_filter else None
        self.planner: Any = None
        if use_planner:
            from baselines.planning import WallFollowingPlanner

            self.planner = WallFollowingPlanner(side=side, max_range=laser.max_range)  # type: ignore[arg-type]
        # Body-frame beam angles for the planner (the mount may mirror them, section 3.7).
        self.body_angles = laser.body_angles()
        self.leveller = ScanLeveller(laser)  # LaserGeometry.level_points, compiled
        # The beams' directions for the planner's repulsion (as scan_points takes them).
        self._beam_cos = np.ascontiguousarray(np.cos(self.body_angles))
        self._beam_sin = np.ascontiguousarray(np.sin(self.body_angles))
        self._beam_ok = np.ascontiguousarray(np.isfinite(self.body_angles))
        self.thrust_tilt = bool(tilt_filter if thrust_tilt is None else thrust_tilt)
        self.max_tilt_correction = float(max_tilt_correction)
        self.squeeze = bool(squeeze)
        self.min_opening = 2.0 * self.distance if min_opening is None else float(min_opening)
        self.min_passage = 2.0 * self.distance if min_passage is None else float(min_passage)
        if not (self.min_passage == 0.0 or self.min_passage >= 0.3):
            raise AgentError(f"min_passage must be 0 or >= 0.3 [m], got {min_passage!r}")
        margins = {"passage_enter_margin": passage_enter_margin, "passage_leave_margin": passage_leave_margin}
        for name, margin in margins.items():
            if not (math.isfinite(margin) and 0.0 <= margin < self.distance):
                raise AgentError(f"{name} must be in [0, distance) [m], got {margin!r}")
        self.passage_enter_margin = float(passage_enter_margin)
        self.passage_leave_margin = float(passage_leave_margin)
        self.bridges_hold_passage = bool(bridges_hold_passage)
        self.scan_heading = bool(scan_heading)
        if not (math.isfinite(scan_time) and scan_time >= 0.0):
            raise AgentError(f"scan_time must be >= 0 [s], got {scan_time!r}")
        self.scan_time = float(scan_time)
        self.height_laser = height_laser
        if low_band is not None and not (len(low_band) == 2 and all(map(math.isfinite, low_band))):
            raise AgentError(f"low_band must be two finite heights (top, bottom) [m], got {low_band!r}")
        empty = low_band is None or low_band[0] >= low_band[1]
        self.low_band = None if empty or low_band is None else (float(low_band[0]), float(low_band[1]))
        self.low_memory = LowObstacleMemory()
        if not (math.isfinite(look_angle) and abs(look_angle) < 0.8):
            raise AgentError(f"look_angle must be within +-0.8 rad, got {look_angle!r}")
        self.look_angle = float(look_angle)
        if not (math.isfinite(climb_clearance) and climb_clearance >= 0.0):
            raise AgentError(f"climb_clearance must be >= 0 [m], got {climb_clearance!r}")
        self.climb_clearance = float(climb_clearance)
        self._reset_low()
        self._reset_heading()
        if not (self.min_opening >= 0.0):
            raise AgentError(f"min_opening must be >= 0 [m], got {min_opening!r}")
        # With a hobby AHRS the tilt, hence the acceleration, is poorer: trust the scans more,
        # or (thrust_tilt) estimate its error as a horizontal bias (the height has none).
        accel = 3.0 if tilt_filter and not self.thrust_tilt else 1.0
        self.filter_config = KalmanConfig(
            accel_sigma=(accel, accel, 0.8),
            bias_sigma=(0.1, 0.1, 0.0) if self.thrust_tilt else None,
            position_sigma=0.1,
            velocity_sigma=0.5,
            bias_initial_sigma=(0.3, 0.3, 0.0) if self.thrust_tilt else 0.3,
        )
        self.baro_sigma = 0.12
        self.odometry_sigma = 0.02
        # Each scan is registered against a keyframe (the reference never advances inside Icp:
        # the agent starts a new run at each keyframe), within 0.3 m of the filter's prediction,
        # on locally straight structure only. The normals are fitted to ``normal_neighbours``
        # consecutive returns (module docstring, "Normals").
        self.icp_config = IcpConfig(
            max_correspondence_distance=0.3,
            normal_neighbours=int(normal_neighbours),
            max_line_spread=float(max_line_spread),
            keyframe_distance=math.inf,
            keyframe_angle=math.inf,
        )
        self.icp = Icp(self.icp_config)
        self.bridged = 0  # points laid on bridged passages at the last scan (guidance)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Forget the filters and the last scan."""
        self.controller.reset()
        if self.tilt is not None:
            self.tilt.reset()
        #: The chapter-6 Kalman filter (6.23)-(6.31): NED position and velocity in the odometry
        #: frame (its x axis the heading at the start), plus the acceleration bias with thrust_tilt.
        self.kf = NedKalmanFilter(self.filter_config)
        self.height_initialised = False
        self.icp.reset()
        self.yaw = 0.0  # gyro-integrated heading of the odometry frame [rad]
        self.laser_time = -math.inf
        self.key_points: FloatArray | None = None
        self.key_yaw = 0.0
        self.key_position = np.zeros(2)
        self.key_time = 0.0
        self.rejections = 0
        #: Laser-odometry counters of the episode: scans fused (all or some directions), of
        #: which degenerate (only the direction across fused), gated out, and failed matches.
        self.degenerate_scans = 0
        self.fused_scans = 0
        self.gated_scans = 0
        self.failed_matches = 0
        self.t = 0.0
        self.t0: float | None = None
        self.reference = (np.zeros(2), np.zeros(2), 0.0)
        self.last: dict[str, Any] = {}
        self.passage = False  # the in-passage decision of the last scan (its hysteresis's state)
        self.bridged = 0
        self._bridged_before = 0

    # ------------------------------------------------------------------------------ guidance
    def guidance(self, points: FloatArray, ranges: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """Position reference relative to the vehicle, velocity reference and heading change.

        Args:
            points: Levelled returns, heading frame [m], shape ``(k, 2)``.
            ranges: The raw scan [m] (for the planner).

        Returns:
            ``(p_r (2,), v_r (2,), dpsi)`` in the heading frame [m, m/s, rad].
        """
        beams = len(points)
        if self.min_opening > 0.0:  # an opening the set distance cannot be held through is wall
            points = close_openings(points, self.min_opening)
        if self.low_band is not None and self.height_laser is not None:  # for the vertical laser's returns
            self.wall_ahead = _nearest_ahead(np.ascontiguousarray(points, dtype=np.float64), 0.15)
        # Heading turned by look_angle to the open side of the direction of travel: the guidance in
        # the travel frame (the heading frame turned back by it), its references turned into the
        # heading frame; the heading change turns the travel frame, hence the heading, alike.
        look = self.look_angle if self.side == "left" else -self.look_angle
        to_travel = rot2(look)
        travel_points = points if look == 0.0 else points @ to_travel.T
        # A passage the set distance cannot be held through, ahead or beside, is structure, unless
        # the vehicle is in one (module docstring, "Passages"). The returns in beam order: the
        # given ones, those of closed openings moved onto them.
        self._bridged_before, self.bridged = self.bridged, 0
        if self.min_passage > 0.0 and not self._in_passage(travel_points):
            bridges = bridge_passages(points[:beams], self.min_passage)
            self.bridged = len(bridges)
            if len(bridges):
                travel_points = np.vstack([travel_points, bridges if look == 0.0 else bridges @ to_travel.T])
        if look == 0.0:
            return self._guide(travel_points, ranges, 0.0)
        p_t, v_t, dpsi = self._guide(travel_points, ranges, look)
        return to_travel.T @ p_t, to_travel.T @ v_t, dpsi

    def _in_passage(self, points: FloatArray) -> bool:
        """Whether the vehicle is in a passage narrower than ``min_passage``: the nearest structure
        abeam on the followed side and abeam on the other (bearings 45-135 deg off the heading
        each, the soft minimum of :func:`nearest_structure`) are nearer together than that.

        Abeam only: at a passage's mouth the structure across it is ahead of the vehicle, and
        the bridge across the mouth must stay (measured as :meth:`_held_distance` measures the
        other side, 20-160 deg, the vehicle turning at the mouth took a pillar ahead for the
        passage's other side, stopped bridging and flew in).

        Args:
            points: Levelled returns, travel frame [m], shape ``(k, 2)``.
        """
        other_side = "right" if self.side == "left" else "left"
        found = nearest_structure(points, self.side, sector=_ABEAM_SECTOR)
        other = None if found is None else nearest_structure(points, other_side, sector=_ABEAM_SECTOR)
        if found is None or other is None:
            self.passage = False
            return False
        width = found[0] + other[0]
        if not self.passage and self.bridges_hold_passage and self._bridged_before > 0:
            return False  # bridged at the last scan: held off them, the vehicle is not in between
        if self.passage:
            self.passage = width < self.min_passage + self.passage_leave_margin
        else:
            self.passage = width < self.min_passage - self.passage_enter_margin
        return self.passage

    def _guide(
        self, points: FloatArray, ranges: FloatArray, look: float
    ) -> tuple[FloatArray, FloatArray, float]:
        """:meth:`guidance` in the travel frame (the heading frame turned by ``look`` [rad])."""
        sign = -1.0 if self.side == "left" else 1.0
        # The structure as seen from the look-ahead point (the vehicle once the speed is up).
        lead = self.lookahead * (self._speed_now() / self.speed if self.speed > 0.0 else 0.0)
        found = nearest_structure(points - np.array([lead, 0.0]), self.side)
        travel: FloatArray | None = None
        if self.planner is not None:
            v = self._planner_velocity(ranges)
            if look != 0.0:
                v = rot2(look) @ v
            if float(np.hypot(*v)) > 1e-6:
                travel = v / float(np.hypot(*v))
        if found is None:
            # Nothing on the wall's side: head for it, diagonally forward.
            direction = travel if travel is not None else np.array([1.0, sign]) / math.sqrt(2.0)
            heading = math.atan2(float(direction[1]), float(direction[0]))
            return np.zeros(2), self._speed_now() * direction, _clip(heading, -0.6, 0.6)
        d, n = found
        # In a passage narrower than twice the set distance (a door, a pillar near the wall, a
        # narrow corridor) the distance cannot be held from both sides: hold the middle.
        held = self._held_distance(points, d)
        # Along the structure, keeping it on the followed side (left: n turned by +90 deg in (x, y)).
        t = np.array([-n[1], n[0]]) if self.side == "left" else np.array([n[1], -n[0]])
        if d > self.distance + 1.0 and travel is not None:
            t = travel  # far from everything: the potential field leads back to a wall
        turn = math.atan2(float(t[1]), float(t[0]))
        slow = 0.5 + 0.5 * max(0.0, math.cos(turn))
        # Slow down before a wall ahead, so that the turn at an inside corner starts in time.
        nearest_ahead = _nearest_ahead(np.ascontiguousarray(points, dtype=np.float64))
        if nearest_ahead < math.inf:
            gap = nearest_ahead - self.distance
            slow = min(slow, _clip(gap / self.slow_distance, 0.3, 1.0))
        # The local-wall reference of (4.65)-(4.67) on the nearest structure, as a wall line with
        # normal n at distance d and direction t (no look-ahead: the speed enters as v_r).
        near = Line(n, d, t, math.atan2(float(t[1]), float(t[0])), 0.0, len(points))
        ref = wall_following_reference(near, held, self._speed_now() * slow, 0.0)
        offset = _clip(d - held, -0.6, 0.6) - (d - held)
        p_ref = np.asarray(ref.position[:2]) + offset * n  # the distance error limited to 0.6 m
        return p_ref, np.asarray(ref.velocity[:2]), _clip(turn, -0.6, 0.6)

    def _held_distance(self, points: FloatArray, d: float) -> float:
        """Distance to hold from the followed structure [m]: the set one, or the passage's middle.

        The nearest structure on the other side (bearings 20-160 deg off the heading towards
        it, the same soft minimum as :func:`nearest_structure`) at ``d_o``: where
        ``d + d_o < 2 r`` the vehicle holds ``(d + d_o) / 2`` from both, else ``r``
        (``r`` = :attr:`distance`; continuous at ``d + d_o = 2 r``). Only the followed side
        counted before: through a door narrower than ``2 r`` in the wall ahead, or past a
        pillar standing nearer than ``2 r`` to the wall at a corner, the vehicle held 1.4 m from
        one side and came within 0.5 m of the other.

        Args:
            points: Levelled returns, heading frame [m], shape ``(k, 2)``.
            d: Distance to the followed structure [m].
        """
        if not self.squeeze:
            return self.distance
        other = nearest_structure(points, "right" if self.side == "left" else "left", sector=_OTHER_SECTOR)
        if other is None:
            return self.distance
        return min(self.distance, 0.5 * (d + other[0]))

    def _planner_velocity(self, ranges: FloatArray) -> FloatArray:
        """The velocity reference of the potential field, (7.1)-(7.3) (``WallFollowingPlanner.plan``).

        The planner's steps up to its velocity, the repulsion (7.3) of the valid returns as one
        compiled loop, without the heading's line fit through the followed side, which the wall
        follower does not use.
        """
        from baselines.planning.wall_following import attractive_force

        planner = self.planner
        r = np.ascontiguousarray(ranges, dtype=np.float64).reshape(-1)
        if r.shape != self._beam_cos.shape:
            raise AgentError(f"scan has {r.size} beams, the laser geometry {self._beam_cos.size}")
        rep_x, rep_y = _repulsion(
            r,
            self._beam_cos,
            self._beam_sin,
            self._beam_ok,
            planner.min_range,
            planner.max_range,
            planner.sigma_2,
        )
        att = attractive_force(planner.target, planner.sigma_1)
        vx = planner.speed_gain * (float(att[0]) - rep_x)
        vy = planner.speed_gain * (float(att[1]) - rep_y)
        speed = math.hypot(vx, vy)
        if speed > planner.max_speed:
            vx, vy = vx * (planner.max_speed / speed), vy * (planner.max_speed / speed)
        return np.array([vx, vy])

    def _reset_low(self) -> None:
        """Forget the obstacles under the scan plane (at the first step after a reset)."""
        self.height_laser_time = -math.inf
        self.wall_ahead = math.inf  # the main laser's nearest return straight ahead [m]
        self.low_memory.reset()
        self.height_ref = self.height  # the height held: the set one, or over a low obstacle [m]

    def _see_low(self, obs: Mapping[str, Any], info: Mapping[str, Any], roll: float, pitch: float) -> None:
        """Remember the vertical laser's returns in the body's height band (module docstring,
        "Under the scan plane"), on each new vertical scan."""
        is_new, self.height_laser_time = new_sample(info, "height_laser", self.height_laser_time)
        if not is_new or self.height_laser is None or self.low_band is None:
            return
        body = self.height_laser.body_points(np.asarray(obs["height_laser"], dtype=np.float64))
        top, bottom = self.low_band
        low = low_returns(level_body_points(body, roll, pitch), top, bottom, self.wall_ahead)
        self.low_memory.add(low, self.kf.position[:2], self.yaw, self.t, -float(self.kf.position[2]))
        # Over what is within reach, with the body's bottom climb_clearance above its top; only
        # over what the main laser would not see at the set height (else, flying high over a low
        # crate, the follower would take a taller one it then sees in the band for one to climb).
        plane = self.height - top - 0.02
        highest = self.low_memory.highest(self.kf.position[:2], CLIMB_RADIUS, below=plane)
        climb = highest + self.climb_clearance - self.height
        self.height_ref = self.height + _clip(climb, 0.0, MAX_CLIMB) if math.isfinite(climb) else self.height

    def _speed_now(self) -> float:
        """Speed reference: zero while holding, then ramping up to the set speed [m/s]."""
        tau = self.t - (self.t0 if self.t0 is not None else self.t) - self.hold_time
        if tau <= 0.0:
            return 0.0
        return self.speed * min(1.0, tau / self.ramp_time) if self.ramp_time > 0.0 else self.speed

    # -------------------------------------------------------------------------------- acting
    def _new_laser(self, info: Mapping[str, Any]) -> bool:
        is_new, self.laser_time = new_sample(info, "laser", self.laser_time)
        return is_new

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from laser, IMU and barometer (never reads ``info["state"]``)."""
        f, rates, roll, pitch, scan = self._estimate(obs, info)
        if self.low_band is not None and self.height_laser is not None and "height_laser" in obs:
            self._see_low(obs, info, roll, pitch)
        if scan is not None:
            self.reference = self.guidance(*scan)
        p_ref, v_ref, dpsi = self.reference
        v_h = rot2(-self.yaw) @ self.kf.velocity[:2]  # odometry frame -> heading frame
        h = -float(self.kf.position[2])
        vh = -float(self.kf.velocity[2])
        corr = self._tilt_correction(float(f[2])) if self.thrust_tilt else np.zeros(2)
        if self.tilt is not None:  # a gyro bias in p, q makes the inner loop hold the angle off
            rates = rates.copy()
            rates[:2] -= self.tilt.bias
        self.last = {
            "p_ref": p_ref,
            "v_ref": v_ref,
            "dpsi": dpsi,
            "velocity": v_h,
            "height": h,
            "tilt_correction": corr,
        }
        return self.controller.command(
            np.array([0.0, 0.0, -h]),
            np.array([v_h[0], v_h[1], -vh]),
            np.array([roll + corr[0], pitch + corr[1], 0.0]),
            rates,
            np.array([p_ref[0], p_ref[1], -self.height_ref]),
            np.array([v_ref[0], v_ref[1], 0.0]),
            (0.0, 0.0),
            dpsi,
        )

    def update_estimate(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """The estimator's part of :meth:`act` alone: no guidance, no stick law.

        The filter, heading, tilt and odometry state move exactly as under :meth:`act` (neither
        reads the guidance or the sticks), so an observer that does not fly the agent
        (:class:`~baselines.wrappers.OdometryEstimatedState`) gets the same estimate for less.

        Returns:
            The thrust-tilt correction ``(d phi, d theta)`` [rad] of this step, shape ``(2,)``
            (zeros where the airframe uses none), as :meth:`act` applies it.
        """
        f = self._estimate(obs, info)[0]
        return self._tilt_correction(float(f[2])) if self.thrust_tilt else np.zeros(2)

    def _estimate(
        self, obs: Mapping[str, Any], info: Mapping[str, Any]
    ) -> tuple[FloatArray, FloatArray, float, float, tuple[FloatArray, FloatArray] | None]:
        """One control step of the estimator: ``(f, rates, roll, pitch, scan)``, ``scan`` the levelled
        points and raw ranges of a new laser scan (else ``None``)."""
        imu = np.asarray(obs["imu"], dtype=np.float64)
        f, rates, att = imu[0:3], imu[3:6], imu[6:9].copy()
        if self.tilt is not None:
            att[0], att[1] = self.tilt.update(rates, float(att[0]), float(att[1]))
        roll, pitch = float(att[0]), float(att[1])
        self.t = float(info.get("t", self.t + self.dt))
        if self.t0 is None:  # the first step after a reset
            self.t0 = self.t
            self._reset_heading()
            self._reset_low()
        # Heading of the odometry frame from the gyros, (4.2).
        yaw_rate = float(rates[2]) - self.yaw_rate_bias
        d_yaw = self.dt * (math.sin(roll) * rates[1] + math.cos(roll) * yaw_rate) / max(math.cos(pitch), 0.1)
        self.yaw = wrap_angle(self.yaw + d_yaw)
        if self.thrust_tilt:
            self._turn_bias(d_yaw)
        euler = np.array([roll, pitch, self.yaw])
        acc = ned_acceleration(f, euler)
        if self.thrust_tilt:  # horizontally the thrust along body z only: the rest is the bias state's
            acc[:2] = ned_acceleration([0.0, 0.0, f[2]], euler)[:2]
        height = baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)
        if self.height_initialised:
            self.kf.predict(acc, self.dt)
        else:  # the first barometer sample sets the height
            x = self.kf.x
            x[2] = -height
            self.kf.x = x
            p = self.kf.P
            p[2, 2] = self.baro_sigma**2
            self.kf.P = p
            self.height_initialised = True
        self.kf.update_height(height, self.baro_sigma)
        if "laser" not in obs:
            raise AgentError("the wall follower needs a laser observation")
        scan = None
        if self._new_laser(info):
            ranges = np.asarray(obs["laser"], dtype=np.float64)
            points = self.leveller.level_points(ranges, roll, pitch)
            # The gyro heading's turn since the middle of the sweep (module docstring, "Heading"):
            # the scan is that much behind the heading it is matched with.
            times = info.get("sample_time", {})
            now = float(times.get("imu", self.t)) if isinstance(times, Mapping) else self.t
            lag = now - (self.laser_time + 0.5 * self.scan_time) if math.isfinite(self.laser_time) else 0.0
            self._scan_lag_turn = (d_yaw / self.dt) * _clip(lag, 0.0, 0.1)
            self._odometry(points)
            if self.key_points is points:  # a new keyframe: its scan's lag
                self._key_lag_turn = self._scan_lag_turn
            scan = (points, ranges)
        return f, rates, roll, pitch, scan

    @property
    def diagnostics(self) -> dict[str, Any]:
        """The laser odometry's counters of the episode (``uav-evaluate`` reports them as ``agent_*``)."""
        return {
            "odometry_fused_scans": self.fused_scans,
            "odometry_degenerate_scans": self.degenerate_scans,
            "odometry_gated_scans": self.gated_scans,
            "odometry_failed_matches": self.failed_matches,
        }

    def _turn_bias(self, d_yaw: float) -> None:
        """Turn the acceleration-bias state (odometry frame) with the heading by ``d_yaw`` [rad].

        The bias is the AHRS's lean, fixed in the body: kept in the odometry frame it must turn
        as the vehicle does, or round a corner it would be applied along the new direction.
        """
        if self.kf.dim != 9:
            return
        # T x and T P T^T with T the identity but for R(d_yaw) on the horizontal bias (6, 7):
        # only those rows and columns change.
        r = rot2(d_yaw)
        x = self.kf.x
        x[6:8] = r @ x[6:8]
        self.kf.x = x
        p = self.kf.P.copy()
        p[6:8, :] = r @ p[6:8, :]
        p[:, 6:8] = p[:, 6:8] @ r.T
        self.kf.P = p

    def _tilt_correction(self, specific_force_z: float) -> FloatArray:
        """``(d phi, d theta)`` [rad] from the filter's acceleration bias (module docstring)."""
        # The filter's bias is subtracted from its input: the acceleration the thrust-only input
        # misses is -b, turned from the odometry frame into the heading frame.
        b = -(rot2(-self.yaw) @ self.kf.bias[:2])
        thrust = max(-specific_force_z, 0.5 * GRAVITY)  # specific force of the thrust [m/s^2]
        corr = np.array([b[1] / thrust, -b[0] / thrust])
        return np.asarray(np.clip(corr, -self.max_tilt_correction, self.max_tilt_correction))

    def _odometry(self, points: FloatArray) -> None:
        """Fuse the position from a keyframe scan match into the Kalman filter.

        Each scan is registered against a keyframe (an earlier scan with the filter's position
        and the gyro heading at its time) by the chapter-6 ICP (:class:`~baselines.odometry.icp.Icp`,
        point-to-line), from the filter's predicted motion since the keyframe. The match measures
        the position in the directions that the scene constrains: those in which its information
        is at least ``1 / odometry_sigma^2`` and, when ICP reports the problem degenerate along a
        direction (a single wall, a corridor: section 6.2.1), only across it. They are fused as
        one projected update (:meth:`~baselines.estimation.kalman.NedKalmanFilter.update_projection`),
        gated at 4 sigma by their innovation. A keyframe is replaced after 1 m, 0.3 rad or 0.5 s
        of motion, or when a match fails, so that the displacement measured is large against the
        range noise.
        """
        if self.key_points is None:
            self._new_key(points)
            return
        d_yaw = wrap_angle(self.yaw - self.key_yaw)
        r_key = rot2(self.key_yaw)
        predicted = np.array([*(r_key.T @ (self.kf.position[:2] - self.key_position)), d_yaw])
        previous = self.icp.pose.copy()
        found = self.icp.register_frame(points, initial_guess=relative(previous, predicted))
        if not found.ok:
            self.failed_matches += 1
            self._new_key(points)
            return
        # Icp reports the increment from the previous scan; its information and degenerate
        # direction are in that scan's frame: turn them back into the keyframe's.
        a = np.eye(3)
        a[:2, :2] = rot2(-float(previous[2]))
        info = a.T @ found.information @ a
        degenerate = None if found.degenerate_direction is None else a.T @ found.degenerate_direction
        self._fuse(self.key_position + r_key @ self.icp.pose[:2], info, degenerate, r_key)
        moved = float(np.hypot(*(self.kf.position[:2] - self.key_position)))
        if moved > 1.0 or abs(d_yaw) > 0.3 or self.t - self.key_time > 0.5:
            self._new_key(points)

    def _reset_heading(self) -> None:
        """Forget the yaw-rate bias learnt from the scan matches (``scan_heading``)."""
        #: Yaw-rate bias learnt from the scan matches [rad/s] and its variance [rad^2/s^2].
        self.yaw_rate_bias = 0.0
        self.yaw_bias_var = 0.02**2
        self.heading_mismatches = 0  # consecutive keyframe turns gated out
        #: The gyro heading's turn between the middle of the latest sweep, and of the keyframe's,
        #: and the step they were read at [rad].
        self._scan_lag_turn = 0.0
        self._key_lag_turn = 0.0

    def _correct_heading(self, scan_turn: float, gyro_turn: float, information: FloatArray) -> None:
        """Correct the gyro heading and learn the yaw-rate bias from a keyframe's scan match.

        Over the keyframe's interval ``dt`` the match measures the turn ``scan_turn`` and the
        gyros integrated ``gyro_turn``; a yaw-rate bias ``b`` left in the gyros makes
        ``e = scan_turn - gyro_turn = -b dt`` plus the match's error, of variance the inverse of
        its marginal rotation information (floored at (2 mrad)^2). A scalar Kalman filter on
        ``b`` (initial sigma 0.02 rad/s, random walk 1e-4 rad/s per root second) takes ``e``; the
        heading takes the share of ``e`` the gyros' uncertainty has, and the filter's
        acceleration-bias state turns with it (:meth:`_turn_bias`).
        """
        dt = self.t - self.key_time
        if dt <= 0.0:
            return
        i = information
        h_tt = float(i[2, 2])
        block = i[:2, :2]
        if abs(float(np.linalg.det(block))) > 1e-12:
            h_tt -= float(i[2, :2] @ np.linalg.solve(block, i[:2, 2]))
        if h_tt <= 0.0:
            return
        var_scan = max(1.0 / h_tt, 0.002**2)
        e = wrap_angle(scan_turn - gyro_turn)
        p = self.yaw_bias_var + (1e-4) ** 2 * dt
        var_gyro = p * dt * dt
        if e * e > 16.0 * (var_gyro + var_scan):  # a mismatch
            self.heading_mismatches += 1
            if self.heading_mismatches < 3:
                return
            # Three in a row: the bias learnt is what is wrong (else it would lock itself in, each
            # match gated against it); take this one with the bias as uncertain as at the start.
            p = max(p, 0.02**2)
            var_gyro = p * dt * dt
        self.heading_mismatches = 0
        k = -dt * p / (var_gyro + var_scan)
        self.yaw_rate_bias += k * e
        self.yaw_bias_var = (1.0 + k * dt) * p
        step = e * var_gyro / (var_gyro + var_scan)
        self.yaw = wrap_angle(self.yaw + step)
        if self.thrust_tilt:
            self._turn_bias(step)

    def _fuse(
        self, measured: FloatArray, information: FloatArray, degenerate: FloatArray | None, r_key: FloatArray
    ) -> None:
        """Fuse a measured horizontal position in the directions a match constrains.

        Args:
            measured: Position from the match, odometry frame [m], shape ``(2,)``.
            information: Information of the match's ``(dx, dy, dtheta)``, keyframe axes, ``(3, 3)``.
            degenerate: The match's degenerate direction ``(dx, dy, dtheta)`` (keyframe axes), or ``None``.
            r_key: Rotation from the keyframe's axes to the odometry frame, ``(2, 2)``.
        """
        if self.scan_heading and degenerate is None and self.t - self.key_time > 0.5:
            # The keyframe's last match (``_odometry`` replaces it after 0.5 s): its turn.
            gyro_turn = wrap_angle(self.yaw - self.key_yaw) - (self._scan_lag_turn - self._key_lag_turn)
            self._correct_heading(float(self.icp.pose[2]), gyro_turn, information)
        # The heading is estimated with the translation: its information marginalised out.
        (i00, i01, i02), (i10, i11, i12), (_, _, h_rr) = information.tolist()
        if h_rr > 1e-9:
            i00, i01 = i00 - i02 * i02 / h_rr, i01 - i02 * i12 / h_rr
            i10, i11 = i10 - i12 * i02 / h_rr, i11 - i12 * i12 / h_rr
        marginal = np.array([[i00, i01], [i10, i11]])
        rows: list[tuple[float, float]] = []
        variances: list[float] = []
        along = None if degenerate is None else degenerate[:2]
        if along is not None and float(np.hypot(*along)) > 0.5:
            # Degenerate along ``along``: only the direction across it is measured.
            along = along / float(np.hypot(*along))
            self.degenerate_scans += 1
            e = np.array([-along[1], along[0]])
            w_e = float(e @ marginal @ e)
            if w_e >= 1.0 / self.odometry_sigma**2:
                rows.append((float(e[0]), float(e[1])))
                variances.append(1.0 / w_e)
        else:
            w, vecs = _eigh(0.5 * (marginal + marginal.T))
            for i in range(2):
                if w[i] >= 1.0 / self.odometry_sigma**2:  # else too weakly constrained by the scene
                    rows.append((float(vecs[0, i]), float(vecs[1, i])))
                    variances.append(1.0 / float(w[i]))
        if not rows:
            return
        # The rows in the odometry frame (keyframe axes turned by r_key), the measured projections,
        # and the innovation's chi-square (the filter's position block only: the rows have no more).
        (k00, k01), (k10, k11) = r_key.tolist()
        mx, my = float(measured[0]), float(measured[1])
        x = self.kf.x
        p = self.kf.P
        d = np.zeros((len(rows), 3))
        z = np.empty(len(rows))
        r_diag = [self.odometry_sigma**2 + v for v in variances]
        nu: list[float] = []
        for k, (e0, e1) in enumerate(rows):
            dx, dy = e0 * k00 + e1 * k01, e0 * k10 + e1 * k11
            d[k, 0], d[k, 1] = dx, dy
            z[k] = dx * mx + dy * my
            nu.append(z[k] - (dx * x[0] + dy * x[1]))
        ps = [[float(p[a, b]) for b in range(2)] for a in range(2)]
        s = [
            [
                d[a, 0] * (ps[0][0] * d[b, 0] + ps[0][1] * d[b, 1])
                + d[a, 1] * (ps[1][0] * d[b, 0] + ps[1][1] * d[b, 1])
                + (r_diag[a] if a == b else 0.0)
                for b in range(len(rows))
            ]
            for a in range(len(rows))
        ]
        if len(rows) == 1:
            nis = nu[0] * nu[0] / s[0][0]
        else:
            det = s[0][0] * s[1][1] - s[0][1] * s[1][0]
            nis = (
                s[1][1] * nu[0] * nu[0] - (s[0][1] + s[1][0]) * nu[0] * nu[1] + s[0][0] * nu[1] * nu[1]
            ) / det
        if nis > _GATE_THRESHOLD[len(rows)] and self.rejections < 3:  # a mismatch
            self.rejections += 1
            self.gated_scans += 1
            return
        if self.rejections >= 3:  # the filter has lost the scene: trust the match again
            p = self.kf.P
            p[[0, 1, 3, 4], [0, 1, 3, 4]] += [0.25, 0.25, 1.0, 1.0]
            self.kf.P = p
        self.rejections = 0
        self.kf.update_projection(d, z, np.diag(r_diag))
        self.fused_scans += 1

    def _new_key(self, points: FloatArray) -> None:
        self.key_points = points
        self.key_time = self.t
        self.key_yaw = self.yaw
        self.key_position = self.kf.position[:2].copy()
        self.icp.reset()
        self.icp.register_frame(points)


def make_wall_follower(env: Any, **kwargs: Any) -> WallFollowAgent:
    """The wall follower for an environment: its laser, barometer, control period and task speed.

    Args:
        env: A wall-following environment.
        **kwargs: Passed on to :class:`WallFollowAgent`.
    """
    from uav_envs.sensors.imu import ComplementaryAttitudeSpec

    task = envinfo.task(env)
    imu = envinfo.sensor(env, "imu")
    complementary = isinstance(
        getattr(getattr(imu, "spec", None), "attitude", None), ComplementaryAttitudeSpec
    )
    path = task.path() if hasattr(task, "path") else None
    height = 1.0 if path is None else float(-np.asarray(path)[0, 2])
    kwargs.setdefault("speed", float(getattr(task, "target_speed", 0.5)))
    kwargs.setdefault("height", height)
    kwargs.setdefault("tilt_filter", complementary)
    kwargs.setdefault("scan_time", float(envinfo.sensor(env, "laser").spec.sweep_time))
    sensors = getattr(getattr(envinfo.unwrapped(env), "suite", None), "sensors", {})
    if "height_laser" in sensors and "height_laser" not in kwargs:
        vertical = sensors["height_laser"]
        kwargs["height_laser"] = LaserGeometry(
            angles=np.asarray(vertical.angles, dtype=np.float64),
            mount_rotation=np.asarray(vertical.mount.rotation, dtype=np.float64),
            mount_position=np.asarray(vertical.mount.position, dtype=np.float64),
            max_range=float(vertical.max_range),
        )
        body = getattr(getattr(envinfo.unwrapped(env), "airframe", None), "collision", None)
        if body is not None and "low_band" not in kwargs:
            # From the main scan plane down to the body's bottom plus LOW_MARGIN (z down from the CG).
            main = envinfo.sensor(env, "laser")
            bottom = 0.5 * float(body.height) - float(body.centre_above_cg) + LOW_MARGIN
            kwargs["low_band"] = (float(main.mount.position[2]), bottom)
            kwargs.setdefault("look_angle", LOOK_ANGLE)
            kwargs.setdefault("climb_clearance", bottom - LOW_MARGIN + CLIMB_MARGIN)
    if complementary:
        kwargs.setdefault("hold_time", 2.0)
        kwargs.setdefault("ramp_time", 6.0)
    return WallFollowAgent(
        envinfo.airframe_name(env),  # type: ignore[arg-type]
        envinfo.control_dt(env),
        envinfo.laser_geometry(env),
        envinfo.baro_p0(env),
        **kwargs,
    )
