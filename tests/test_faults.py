"""Fault injection: each fault against its definition, on a clean twin run with the same seed.

The wrapper leaves the environment's own draws alone, so a clean environment and a wrapped one
reset with the same seed and driven by the same sticks produce the same clean samples; the
difference between the two observations is the fault, which is checked against its definition
(fraction of dropped beams, burst width, window edges, bias step, zone profile, delay, the
(1 - cos) gust profile).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent
from uav_envs.faults import (
    FAULTS,
    BaroLag,
    BaroStuck,
    CameraBlackout,
    Fault,
    FaultError,
    Gust,
    ImuBiasJump,
    LaserBlackout,
    LaserBursts,
    LaserDropout,
    MagneticZones,
    SensorFaults,
)
from uav_envs.maps import MagneticZone

HOVER = "uav_envs/QuadHover-v0"


def twin_run(
    faults: list[Fault], steps: int = 60, env_id: str = HOVER, seed: int = 4, **kwargs: Any
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """Observations of a clean and a faulted run, and the faulted run's infos (trim sticks)."""
    clean = gymnasium.make(env_id, **kwargs)
    faulted = SensorFaults(gymnasium.make(env_id, **kwargs), faults)
    o0, _ = clean.reset(seed=seed)
    o1, i1 = faulted.reset(seed=seed)
    sticks = clean.unwrapped.airframe.sticks.astype(np.float32)
    clean_obs, fault_obs, infos = [o0], [o1], [i1]
    for _ in range(steps):
        o0, _, term0, _, _ = clean.step(sticks)
        o1, _, term1, _, i1 = faulted.step(sticks)
        clean_obs.append(o0)
        fault_obs.append(o1)
        infos.append(i1)
        assert term0 == term1
        if term0:
            break
    clean.close()
    faulted.close()
    return clean_obs, fault_obs, infos


def new_samples(infos: list[dict[str, Any]], key: str) -> list[int]:
    """Indices of the steps that carry a new sample of ``key``."""
    out, last = [], None
    for i, info in enumerate(infos):
        ts = info["sample_time"][key]
        if ts != last:
            out.append(i)
            last = ts
    return out


# ------------------------------------------------------------------------------------- laser
def test_dropout_drops_the_given_fraction_of_beams() -> None:
    p = 0.3
    clean, faulted, infos = twin_run([LaserDropout(p)], steps=50)
    dropped = kept = 0
    for i in new_samples(infos, "laser"):
        c, f = clean[i]["laser"], faulted[i]["laser"]
        valid = c > 0
        assert np.all(f[~valid] == 0)
        changed = f != c
        assert np.all(f[changed] == 0)
        dropped += int(np.sum(changed & valid))
        kept += int(np.sum(~changed & valid))
    n = dropped + kept
    assert n > 15_000
    # Binomial: within 5 standard deviations of n p.
    assert abs(dropped - n * p) < 5.0 * math.sqrt(n * p * (1 - p))


def test_held_scans_keep_their_dropped_beams() -> None:
    _, faulted, infos = twin_run([LaserDropout(0.5)], steps=20)
    for i in range(1, len(infos)):
        if infos[i]["sample_time"]["laser"] == infos[i - 1]["sample_time"]["laser"]:
            np.testing.assert_array_equal(faulted[i]["laser"], faulted[i - 1]["laser"])


def test_bursts_are_runs_of_the_given_width() -> None:
    width = 40
    clean, faulted, infos = twin_run([LaserBursts(0.5, width)], steps=60)
    bursts = 0
    for i in new_samples(infos, "laser"):
        c, f = clean[i]["laser"], faulted[i]["laser"]
        changed = np.flatnonzero(f != c)
        if changed.size == 0:
            continue  # no burst, or one on beams that had no return anyway
        bursts += 1
        assert np.all(f[changed] == 0)
        # Inside one window of `width` beams, and every beam of some such window is dark.
        assert changed[-1] - changed[0] < width
        starts = range(max(0, changed[-1] - width + 1), min(changed[0], c.size - width) + 1)
        assert any(np.all(f[s : s + width] == 0) for s in starts)
    assert bursts >= 5


def test_bursts_come_at_the_given_rate_and_place() -> None:
    """On a scan of all valid beams every burst shows: count, width and uniform placement."""
    p, width, n_beams, n = 0.3, 25, 1081, 4000
    fault = LaserBursts(p, width)
    fault.bind(gymnasium.spaces.Box(0.0, 30.0, (n_beams,), np.float32))
    fault.reset(None, np.random.default_rng(5))
    scan = np.ones(n_beams, dtype=np.float32)
    firsts = []
    for k in range(n):
        dark = np.flatnonzero(fault.corrupt(scan, 0.025 * k, np.zeros(3)) == 0)
        if dark.size:
            assert dark.size == width and dark[-1] - dark[0] == width - 1
            firsts.append(dark[0])
    assert abs(len(firsts) - n * p) < 5.0 * math.sqrt(n * p * (1 - p))
    # Uniform over the n_beams - width + 1 places: mean in the middle (5 standard errors).
    places = n_beams - width + 1
    sd = math.sqrt((places**2 - 1) / 12.0 / len(firsts))
    assert abs(np.mean(firsts) - (places - 1) / 2.0) < 5.0 * sd
    assert min(firsts) < 0.05 * places and max(firsts) > 0.95 * places


def test_blackout_exactly_in_its_window() -> None:
    start, end = 0.3, 0.6
    clean, faulted, infos = twin_run([LaserBlackout(start, end)], steps=45)
    inside = 0
    for c, f, info in zip(clean, faulted, infos, strict=True):
        ts = info["sample_time"]["laser"]
        if start <= ts < end:
            assert np.all(f["laser"] == 0)
            inside += 1
        else:
            np.testing.assert_array_equal(f["laser"], c["laser"])
        assert ("laser_blackout" in info["faults"]) == (start <= info["t"] < end)
    assert inside >= 14


# --------------------------------------------------------------------------- IMU, barometer
def test_imu_bias_jump_adds_the_step_from_its_time() -> None:
    t_jump = 0.4
    accel, gyro, att = np.array([0.3, -0.2, 0.1]), np.array([0.01, 0.0, -0.02]), np.array([0.0, 0.01, 0.05])
    clean, faulted, infos = twin_run([ImuBiasJump(t_jump, accel, gyro, att)], steps=40)
    step = np.concatenate([accel, gyro, att])
    after = 0
    for c, f, info in zip(clean, faulted, infos, strict=True):
        d = f["imu"].astype(np.float64) - c["imu"].astype(np.float64)
        if info["sample_time"]["imu"] >= t_jump:
            np.testing.assert_allclose(d, step, atol=2e-6)
            after += 1
        else:
            np.testing.assert_array_equal(d, 0.0)
    assert 15 <= after < len(infos)


def test_magnetic_zone_yaw_error_follows_the_zone_profile() -> None:
    # The hover start is (2, 2) (perturbed at reset): the vehicle starts inside the zone.
    zone = MagneticZone(center=(2.2, 2.0), radius=0.8, yaw_error=0.3)
    clean, faulted, infos = twin_run([MagneticZones([zone])], steps=30)
    seen_inside = False
    for c, f, info in zip(clean, faulted, infos, strict=True):
        x, y = info["state"]["position"][:2]
        d = math.hypot(x - 2.2, y - 2.0)
        expected = 0.3 * (1.0 - d / 0.8) if d < 0.8 else 0.0
        seen_inside |= expected > 0.0
        err = math.remainder(float(f["imu"][8]) - float(c["imu"][8]), 2.0 * math.pi)
        assert err == pytest.approx(expected, abs=2e-6)
        np.testing.assert_array_equal(f["imu"][:8], c["imu"][:8])
    assert seen_inside


def test_baro_stuck_holds_the_last_reading_before_its_window() -> None:
    start, end = 0.3, 0.7
    clean, faulted, infos = twin_run([BaroStuck(start, end)], steps=50)
    before = [c["baro"] for c, info in zip(clean, infos, strict=True) if info["sample_time"]["baro"] < start]
    held = before[-1]
    for c, f, info in zip(clean, faulted, infos, strict=True):
        ts = info["sample_time"]["baro"]
        np.testing.assert_array_equal(f["baro"], held if start <= ts < end else c["baro"])
    assert len({float(c["baro"][0]) for c in clean}) > 5  # the clean reading does move


def test_baro_lag_delays_each_reading() -> None:
    lag = 0.2
    clean, faulted, infos = twin_run([BaroLag(lag)], steps=50)
    times = np.array([info["sample_time"]["baro"] for info in infos])
    for f, ts in zip(faulted, times, strict=True):
        j = np.flatnonzero(times <= ts - lag + 1e-9)
        expected = clean[int(j[-1]) if j.size else 0]["baro"]
        np.testing.assert_array_equal(f["baro"], expected)


# ---------------------------------------------------------------------------- camera, wind
def test_camera_blackout_exactly_in_its_window() -> None:
    start, end = 0.2, 0.5
    clean, faulted, infos = twin_run([CameraBlackout(start, end, level=7)], steps=35, camera="down")
    inside = 0
    for c, f, info in zip(clean, faulted, infos, strict=True):
        if start <= info["sample_time"]["camera"] < end:
            assert np.all(f["camera"] == 7)
            inside += 1
        else:
            np.testing.assert_array_equal(f["camera"], c["camera"])
    assert inside >= 3
    assert np.ptp(clean[-1]["camera"]) > 20  # a textured floor, not a uniform frame


def test_gust_blows_the_one_minus_cosine_profile() -> None:
    start, duration, peak = 0.2, 0.6, np.array([2.0, -1.0, 0.0])
    env = SensorFaults(gymnasium.make(HOVER, wind=0.0), [Gust(start, duration, peak)])
    _, info = env.reset(seed=2)
    plan = env.unwrapped.plan
    sticks = env.unwrapped.airframe.sticks.astype(np.float32)
    blown = 0
    for _ in range(50):
        t, pos = info["t"], info["state"]["position"]
        _, _, term, _, info = env.step(sticks)
        # The step's wind is drawn at its start: time t, position pos (wall gain 1.5 over 0.5 m).
        tau = t - start
        shape = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / duration)) if 0.0 < tau < duration else 0.0
        factor = 1.0 + 1.5 * math.exp(-plan.wall_distance(pos) / 0.5)
        np.testing.assert_allclose(info["wind"], peak * shape * factor, atol=1e-12)
        blown += shape > 0.0
        assert not term
    env.close()
    assert blown >= 25


# --------------------------------------------------------------------- wrapper, seeding, checks
def test_wrapper_is_deterministic_and_leaves_the_environment_alone() -> None:
    faults = [LaserDropout(0.2), LaserBursts(0.5, 20)]
    _, a, infos_a = twin_run(faults, steps=20, seed=9)
    _, b, _ = twin_run(faults, steps=20, seed=9)
    _, c, _ = twin_run(faults, steps=20, seed=10)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x["laser"], y["laser"])
    assert any(not np.array_equal(x["laser"], y["laser"]) for x, y in zip(a, c, strict=False))
    plain = gymnasium.make(HOVER)
    plain.reset(seed=9)
    sticks = plain.unwrapped.airframe.sticks.astype(np.float32)
    for info in infos_a[1:]:
        *_, pinfo = plain.step(sticks)
        np.testing.assert_array_equal(pinfo["state"]["position"], info["state"]["position"])
    plain.close()


def _check(env: gymnasium.Env[Any, Any]) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if "different from the unwrapped" not in str(w.message)]
    assert not unexpected, unexpected


def _all_faults() -> list[Fault]:
    faults: list[Fault] = [
        LaserDropout(0.1),
        LaserBursts(0.5, 30),
        LaserBlackout(0.0, 0.05),
        ImuBiasJump(0.0, accel=(60.0, 0.0, 0.0), attitude=(0.0, 3.0, 4.0)),  # saturates and wraps
        MagneticZones([MagneticZone((2.0, 2.0), 3.0, 0.5)]),
        BaroStuck(0.0, 0.1),
        BaroLag(0.1),
        Gust(0.0, 0.5, (1.0, 0.0, 0.0)),
    ]
    return faults


def test_env_checker_passes_with_every_fault() -> None:
    _check(SensorFaults(gymnasium.make(HOVER), _all_faults()))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [k for k in gymnasium.registry if k.startswith("uav_envs/")])
def test_env_checker_passes_for_every_environment(env_id: str) -> None:
    # The camera fault on the small hover plans only: rendering the large Navigate and mission plans
    # at every checker step takes minutes and checks nothing more.
    if "Hover" in env_id:
        _check(
            SensorFaults(gymnasium.make(env_id, camera="down"), [*_all_faults(), CameraBlackout(0.0, 0.2)])
        )
    else:
        _check(SensorFaults(gymnasium.make(env_id), _all_faults()))


def test_faults_reach_the_sensor_agents() -> None:
    """The wall follower flies on the faulted scan: its sticks change once the laser is dark."""
    env_id = "uav_envs/QuadWallFollow-v0"
    actions = []
    for faults in ([], [LaserBlackout(0.2, 10.0)]):
        env = SensorFaults(gymnasium.make(env_id), faults)
        agent = make_agent("quadrotor-wallfollow-sensors", env)
        obs, info = env.reset(seed=1)
        agent.reset(seed=1)
        run = []
        for _ in range(25):
            a = agent.act(obs, {k: info[k] for k in ("t", "sample_time")})
            run.append(a)
            obs, _, _, _, info = env.step(a)
        env.close()
        actions.append(np.array(run))
    np.testing.assert_array_equal(actions[0][:10], actions[1][:10])
    assert not np.allclose(actions[0][15:], actions[1][15:])


# -------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: LaserDropout(1.5), "fraction must be in"),
        (lambda: LaserDropout(float("nan")), "must not be NaN"),
        (lambda: LaserDropout("0.1"), "must be a number"),  # type: ignore[arg-type]
        (lambda: LaserBursts(0.5, 0), "width must be"),
        (lambda: LaserBursts(0.5, 2.5), "width must be"),  # type: ignore[arg-type]
        (lambda: LaserBlackout(2.0, 1.0), "must be after start"),
        (lambda: LaserBlackout(-1.0, 1.0), "start must be a time"),
        (lambda: LaserBlackout(0.0, 1.0, key="camera"), "key must be one of"),
        (lambda: ImuBiasJump(1.0, gyro=(0.0, 0.0)), "gyro must be 3 finite"),
        (lambda: ImuBiasJump(math.inf), "time must be a time"),
        (lambda: MagneticZones([]), "at least one zone"),
        (lambda: MagneticZones([MagneticZone((0.0, 0.0), -1.0, 0.1)]), "radius must be positive"),
        (lambda: BaroLag(0.0), "lag must be positive"),
        (lambda: BaroStuck(1.0, 1.0), "must be after start"),
        (lambda: CameraBlackout(0.0, 1.0, level=300), "level must be"),
        (lambda: Gust(0.0, 0.0, (1.0, 0.0, 0.0)), "duration must be positive"),
        (lambda: Gust(0.0, 1.0, (1e3, 0.0, 0.0)), "at most 20"),
    ],
)
def test_bad_parameters_are_named(make: Any, match: str) -> None:
    with pytest.raises(FaultError, match=match):
        make()


def test_faults_that_do_not_fit_the_environment() -> None:
    env = gymnasium.make(HOVER)
    with pytest.raises(FaultError, match="corrupts 'camera', but the observation has only"):
        SensorFaults(env, [CameraBlackout(0.0, 1.0)])
    with pytest.raises(FaultError, match="exceeds the scan's 1081 beams"):
        SensorFaults(env, [LaserBursts(0.5, 2000)])
    with pytest.raises(FaultError, match="is not a Fault"):
        SensorFaults(env, ["laser_dropout"])  # type: ignore[list-item]
    env.close()


def test_registry_names_every_fault() -> None:
    assert set(FAULTS) == {
        "laser_dropout",
        "laser_bursts",
        "laser_blackout",
        "imu_bias_jump",
        "magnetic_zones",
        "baro_stuck",
        "baro_lag",
        "camera_blackout",
        "gust",
    }
    assert all(cls.name == name for name, cls in FAULTS.items())


@pytest.mark.slow
def test_fault_table_cases_fit_their_agents_environments() -> None:
    """Every row of docs/make_fault_table.py builds (the faults fit each agent's environment)."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "docs" / "make_fault_table.py"
    spec = importlib.util.spec_from_file_location("make_fault_table", path)
    assert spec is not None and spec.loader is not None
    table = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = table  # its dataclasses look their module up
    try:
        spec.loader.exec_module(table)
    finally:
        del sys.modules[spec.name]
    for _agent, env_id, kwargs in table.AGENTS:
        env = gymnasium.make(env_id, **kwargs)
        for case in table.FAULTS:
            if case.camera_only and "camera" not in kwargs:
                with pytest.raises(FaultError, match="corrupts 'camera'"):
                    SensorFaults(env, case.faults(env, table.ONSET))
            else:
                SensorFaults(env, case.faults(env, table.ONSET))
        env.close()
