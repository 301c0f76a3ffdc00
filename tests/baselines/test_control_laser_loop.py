"""The coaxial dual loop flown on laser references only: corner hover of section 4.7 on the
nonlinear model of chapter 4 (integrated without PyBullet), with exact ranges to two walls."""

from __future__ import annotations

import math

import numpy as np

from baselines.control import CoaxialOuterController, FilteredDifference, corner_reference, fit_wall
from uav_envs.vehicles.coaxial import CoaxialHelicopter

DT = 0.02
ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)  # UTM-30LX-like
# Level NED walls: front x = 3 (normal +x), left y = -2.5 (normal -y).
WALLS = (((1.0, 0.0), 3.0), ((0.0, -1.0), 2.5))


def scan(position: np.ndarray, yaw: float) -> np.ndarray:
    """Exact ranges from ``position`` with heading ``yaw`` (tilt neglected); 0 = no return."""
    best = np.full(ANGLES.shape, np.inf)
    for normal, offset in WALLS:
        dist = offset - (normal[0] * position[0] + normal[1] * position[1])
        c = np.cos(ANGLES - (math.atan2(normal[1], normal[0]) - yaw))
        with np.errstate(divide="ignore"):
            best = np.minimum(best, np.where(c > 1e-9, dist / c, np.inf))
    return np.where(best < 30.0, best, 0.0)


def test_corner_hover_from_laser_ranges():
    heli = CoaxialHelicopter()
    x, _ = heli.trim_state()
    x[8] = 0.2  # start yawed 0.2 rad from the left wall
    ctrl = CoaxialOuterController()
    ctrl.reset(x[6:9])
    vel = FilteredDifference(time_constant=0.1)
    sub = 8
    h = DT / sub
    for _ in range(round(12.0 / DT)):
        r = scan(x[0:3], float(x[8]))
        front = fit_wall(r, ANGLES, sector=(-0.5, 0.5))
        left = fit_wall(r, ANGLES, sector=(-2.0, -1.1))
        # Hover 2 m from both walls (section 4.7) at the start height (a height sensor reads -z).
        ref = corner_reference(front, left, 2.0, 2.0, height=-x[2], height_ref=0.0)
        v = vel.update(-ref.position, DT)  # the vehicle moves opposite to its offset from the target
        s = ctrl.step(x[6:9], x[9:12], v, ref.position, float(x[8]) + ref.heading)
        for _ in range(sub):
            x = x + h * heli.derivative(x + 0.5 * h * heli.derivative(x, s), s)
    np.testing.assert_allclose(x[0:3], [1.0, -0.5, 0.0], atol=0.02)
    assert abs(x[8]) < 0.01  # heading parallel to the left wall
