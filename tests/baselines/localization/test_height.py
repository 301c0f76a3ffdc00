"""Height from the vertical laser (section 9.2.2): exact synthetic scans and a flight in lab_room."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from baselines.localization.height import HeightConfig, HeightEstimator
from baselines.mapping.transforms import euler_matrix

#: The simulator's vertical mount (scanner x down, y forward), 0.1 m below the CG.
MOUNT = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
LEVER = np.array([0.0, 0.0, 0.1])
ANGLES = np.linspace(-math.radians(135.0), math.radians(135.0), 1081)  # UTM-30LX


def exact_scan(
    height: float,
    roll: float,
    pitch: float,
    table: tuple[float, float] | None = (0.2, 0.8),
    top: float = 0.75,
    slope: float = 0.0,
) -> np.ndarray:
    """Exact ranges to a floor ``height`` below the CG (rising by ``tan(slope)`` per metre forward)
    and a table top ``top`` above the floor over forward offsets ``table`` [m] (level frame)."""
    level = euler_matrix(roll, pitch, 0.0)
    u = np.column_stack([np.cos(ANGLES), np.sin(ANGLES), np.zeros_like(ANGLES)]) @ (level @ MOUNT).T
    o = level @ LEVER
    k = math.tan(slope)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = (height - o[2] - k * o[0]) / (u[:, 2] + k * u[:, 0])
        t_top = (height - top - o[2]) / u[:, 2]
    r = np.where(t_floor > 0.0, t_floor, 0.0)
    if table is not None:
        x = o[0] + t_top * u[:, 0]
        on = (t_top > 0.0) & (x >= table[0]) & (x <= table[1])
        r = np.where(on, t_top, r)
    return np.where(r > 30.0, 0.0, r)


@pytest.mark.parametrize(("roll", "pitch"), [(0.0, 0.0), (0.05, -0.04), (-0.07, 0.06), (0.03, 0.09)])
def test_floor_under_a_table_top_exact(roll: float, pitch: float) -> None:
    est = HeightEstimator(ANGLES, MOUNT, LEVER)
    e = est.estimate(exact_scan(1.2, roll, pitch), roll, pitch)
    assert e.valid and e.height == pytest.approx(1.2, abs=1e-9)
    depths = sorted(round(v.depth, 6) for v in e.levels)
    assert depths == pytest.approx([0.45, 1.2], abs=1e-6)  # the table top is the nearer level line
    assert 0.0 < e.sigma < 0.02


def test_tilt_is_eq_9_8_in_this_scanner_frame() -> None:
    # The thesis's scanner x lies along the floor line at zero pitch, so (9.8) subtracts pi/2; the
    # simulator's beam 0 looks down, so here the floor's normal angle is alpha = -theta and
    # delta_alpha = alpha + theta. A ramp of 8 deg is 8 deg out of level.
    cfg = HeightConfig(max_tilt=math.radians(20.0))
    est = HeightEstimator(ANGLES, MOUNT, LEVER, cfg)
    for pitch in (-0.1, 0.0, 0.07):
        for slope in (0.0, math.radians(8.0)):
            e = est.estimate(exact_scan(1.2, 0.0, pitch, table=None, slope=slope), 0.0, pitch)
            floor = max(e.levels, key=lambda v: v.length)
            wrapped = (floor.line.alpha + pitch + math.pi) % (2.0 * math.pi) - math.pi
            assert floor.tilt == pytest.approx(abs(wrapped), abs=1e-6)
            assert floor.tilt == pytest.approx(slope, abs=1e-6)
    # With the default 5 deg threshold the ramp is not a level line, so no floor.
    ramp = HeightEstimator(ANGLES, MOUNT, LEVER).estimate(
        exact_scan(1.2, 0.0, 0.0, None, slope=0.14), 0.0, 0.0
    )
    assert not ramp.valid and math.isnan(ramp.height)


def test_the_furthest_level_line_wins_even_when_shorter() -> None:
    # A 3 m table top under most of the fan and, past its shadow, a short stretch of floor
    # (4.7-6 m ahead): the floor is the furthest level line and is taken although the table
    # top is longer.
    est = HeightEstimator(ANGLES, MOUNT, LEVER)
    r = exact_scan(1.2, 0.0, 0.0, table=(-1.5, 1.5))
    r[(ANGLES < -1.2) | (math.atan(6.0 / 1.1) < ANGLES)] = 0.0  # the rest of the floor is out of sight
    e = est.estimate(r, 0.0, 0.0)
    assert e.valid and e.height == pytest.approx(1.2, abs=1e-9)
    table = next(v for v in e.levels if abs(v.depth - 0.45) < 1e-6)
    floor = next(v for v in e.levels if abs(v.depth - 1.2) < 1e-6)
    assert table.length > 2.0 > floor.length


def test_noise_matches_the_reported_sigma() -> None:
    rng = np.random.default_rng(3)
    est = HeightEstimator(ANGLES, MOUNT, LEVER, HeightConfig(attitude_sigma=0.0))
    clean = exact_scan(1.2, 0.02, -0.03)
    errors, sigmas = [], []
    for _ in range(40):
        noisy = np.where(
            clean > 0, np.round((clean * (1 + 0.01 * rng.standard_normal(clean.size))) / 1e-3) * 1e-3, 0
        )
        e = est.estimate(noisy, 0.02, -0.03)
        assert e.valid
        errors.append(e.height - 1.2)
        sigmas.append(e.sigma)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    # The weighted mean of ~500 returns with 1 % noise: about a millimetre; the sigma must be
    # of the same size (within a factor of 2.5 either way).
    assert rms < 0.004
    assert 0.4 < rms / float(np.mean(sigmas)) < 2.5


def test_no_floor_and_bad_input() -> None:
    est = HeightEstimator(ANGLES, MOUNT, LEVER)
    e = est.estimate(np.zeros_like(ANGLES), 0.0, 0.0)
    assert not e.valid and math.isnan(e.height) and e.n_points == 0
    with pytest.raises(ValueError, match="shape"):
        est.estimate(np.zeros(10), 0.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        est.estimate(np.zeros_like(ANGLES), math.nan, 0.0)
    with pytest.raises(ValueError, match="mount_rotation"):
        HeightEstimator(ANGLES, np.diag([1.0, 1.0, -1.0]), LEVER)
    with pytest.raises(ValueError, match="max_tilt"):
        HeightConfig(max_tilt=-1.0)


def fly_over_tables(path: np.ndarray, steps: int, seed: int = 1, every: int = 5) -> np.ndarray:
    """Fly ``path`` in lab_room.

    Returns rows ``(t, true height, laser height, valid, baro height, x, table seen)``.
    """
    import gymnasium

    import uav_envs  # noqa: F401
    from baselines.agents import envinfo
    from baselines.agents.waypoints import WaypointAgent
    from baselines.estimation import baro_height
    from uav_envs.maps import load_floor_plan

    plan = load_floor_plan("lab_room")
    plan = dataclasses.replace(plan, waypoints={**plan.waypoints, "over_tables": path})
    env = gymnasium.make("uav_envs/QuadWaypoints-v0", height_laser=True, floor_plan=plan, path="over_tables")
    obs, info = env.reset(seed=seed)
    laser = envinfo.sensor(env, "height_laser")
    est = HeightEstimator(laser.angles, laser.mount.rotation, laser.mount.position)
    agent = WaypointAgent("quadrotor", envinfo.control_dt(env), path, speed=0.5)
    agent.reset()
    p0 = envinfo.baro_p0(env)
    rows = []
    for k in range(steps):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        if terminated or truncated:
            break
        if k % every:
            continue
        roll, pitch = (float(v) for v in obs["imu"][6:8])  # the IMU's attitude, not the truth
        e = est.estimate(obs["height_laser"], roll, pitch)
        truth = -float(info["state"]["position"][2])  # the floor is at height 0
        table = any(abs(v.depth - (truth - 0.75)) < 0.05 for v in e.levels)
        baro = baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), p0)
        rows.append((info["t"], truth, e.height, e.valid, baro, info["state"]["position"][0], table))
    env.close()
    return np.array(rows, dtype=np.float64)


@pytest.mark.slow
def test_flight_over_a_table_against_truth_and_barometer() -> None:
    # Across table_1 (x 2.5-3.1 at y 2.6, top 0.75 m) at 1.2 m.
    rows = fly_over_tables(np.array([[1.9, 2.6, 1.2], [3.7, 2.6, 1.2]]), 300)
    assert len(rows) > 40 and rows[:, 3].all()
    assert rows[:, 6].sum() >= 10  # the table top was in view for a good part of the flight
    err = rows[:, 2] - rows[:, 1]
    baro = rows[:, 4] - rows[:, 1]
    rms, baro_rms = float(np.sqrt(np.mean(err**2))), float(np.sqrt(np.mean(baro**2)))
    print(f"laser height rms {rms:.4f} m (max {np.max(np.abs(err)):.4f}), barometer rms {baro_rms:.4f} m")
    # The error budget of the data-sheet sensor model: the UTM-30LX's 30 mm range sigma (1 % of
    # range gave 12 mm at these ranges) and the IG-500N's attitude read as RMS (0.5 deg), which
    # tilts the fitted floor. Measured on seed 1: 0.018 m RMS, 0.043 m max (with the 3-sigma
    # attitude reading alone 0.012 m and 0.020 m; under 0.01 m with sensor_model="thesis").
    assert rms < 0.03 and np.max(np.abs(err)) < 0.06
    # Section 9.2.2: the barometer alone is not accurate enough indoors.
    assert baro_rms > 3.0 * rms


@pytest.mark.slow
def test_hover_over_a_table_in_quad_hover() -> None:
    # QuadHover-v0 in lab_room as packaged: its hover start and goal lie over table_3 (x 3.9-4.5,
    # y 2.0-3.2, top 0.75 m); the start is perturbed by up to 0.5 m, so the table is under the
    # vehicle or beside it, and the floor must be found either way.
    import gymnasium

    import uav_envs  # noqa: F401
    from baselines.agents import envinfo
    from baselines.agents.waypoints import WaypointAgent
    from baselines.estimation import baro_height

    env = gymnasium.make("uav_envs/QuadHover-v0", height_laser=True, floor_plan="lab_room")
    assert env.unwrapped.plan.goals["hover_point"] == (4.2, 2.6, 1.2)  # type: ignore[attr-defined]
    obs, info = env.reset(seed=2)
    laser = envinfo.sensor(env, "height_laser")
    est = HeightEstimator(laser.angles, laser.mount.rotation, laser.mount.position)
    agent = WaypointAgent("quadrotor", envinfo.control_dt(env), [[4.2, 2.6, 1.2], [4.2, 2.6, 1.2]])
    agent.reset()
    p0 = envinfo.baro_p0(env)
    err, baro, over_table = [], [], 0
    for k in range(150):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        assert not (terminated or truncated)
        if k % 5:
            continue
        e = est.estimate(obs["height_laser"], float(obs["imu"][6]), float(obs["imu"][7]))
        assert e.valid
        x, y, z = info["state"]["position"]
        err.append(e.height + z)  # the floor is at height 0, the truth is -z
        baro.append(baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), p0) + z)
        over_table += int(3.9 <= x <= 4.5 and 2.0 <= y <= 3.2)
    env.close()
    assert over_table >= 10
    rms, baro_rms = float(np.sqrt(np.mean(np.square(err)))), float(np.sqrt(np.mean(np.square(baro))))
    assert rms < 0.01 and baro_rms > 3.0 * rms
