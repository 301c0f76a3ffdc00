"""Tests of the wind and gust model against its defining equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_envs.vehicles.wind import Gust, GustModel, one_minus_cosine

ORIGIN = np.zeros(3)


def sample(model: GustModel, times: np.ndarray, position=ORIGIN, wall_distance=None) -> np.ndarray:
    return np.array([model.velocity(t, position, wall_distance) for t in times])


def test_zero_intensity_is_exactly_zero_and_draws_nothing() -> None:
    rng = np.random.default_rng(3)
    before = rng.bit_generator.state
    model = GustModel(0.0, rng, gust_rate=5.0)
    v = sample(model, np.linspace(0.0, 50.0, 501), wall_distance=0.0)
    assert np.array_equal(v, np.zeros_like(v))
    assert rng.bit_generator.state == before


def test_same_seed_same_sequence_and_reset_replays() -> None:
    times = np.arange(0.0, 30.0, 0.02)
    a = sample(GustModel(0.4, np.random.default_rng(7), gust_rate=0.5), times)
    b = sample(GustModel(0.4, np.random.default_rng(7), gust_rate=0.5), times)
    c = sample(GustModel(0.4, np.random.default_rng(8), gust_rate=0.5), times)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    model = GustModel(0.4, np.random.default_rng(1), gust_rate=0.5)
    sample(model, times)
    model.reset(np.random.default_rng(7))
    assert np.array_equal(sample(model, times), a)


def test_gauss_markov_std_and_correlation_time() -> None:
    """Stationary std and correlation time of the first-order Gauss-Markov process."""
    sigma, tau, dt, n = 0.5, 2.0, 0.1, 100_000
    model = GustModel(
        sigma, np.random.default_rng(11), correlation_time=tau, correlation_length=math.inf, gust_rate=0.0
    )
    v = sample(model, np.arange(n) * dt)
    std = v.std(axis=0)
    assert std[0] == pytest.approx(sigma, rel=0.05)
    assert std[1] == pytest.approx(sigma, rel=0.05)
    assert std[2] == pytest.approx(0.5 * sigma, rel=0.05)
    lag = 5  # autocorrelation exp(-lag dt / tau) = 0.78
    for k in range(3):
        x = v[:, k] - v[:, k].mean()
        rho = float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))
        assert -lag * dt / math.log(rho) == pytest.approx(tau, rel=0.05)


def test_motion_through_frozen_eddies_decorrelates() -> None:
    """Moving at speed V the correlation decays at 1/tau + V/L."""
    tau, length, speed, dt, n = 2.0, 3.0, 1.5, 0.1, 60_000
    model = GustModel(
        1.0, np.random.default_rng(5), correlation_time=tau, correlation_length=length, gust_rate=0.0
    )
    times = np.arange(n) * dt
    v = np.array([model.velocity(t, (speed * t, 0.0, 0.0)) for t in times])[:, 0]
    x = v - v.mean()
    rho = float(np.dot(x[:-1], x[1:]) / np.dot(x, x))
    expected = math.exp(-dt / tau - speed * dt / length)
    assert rho == pytest.approx(expected, abs=0.01)


def test_scripted_gust_matches_the_one_minus_cosine_profile() -> None:
    model = GustModel(0.0, np.random.default_rng(0), wall_gain=1.5, wall_length=0.5)
    model.add_gust(start=1.0, duration=2.0, peak=(3.0, -1.0, 0.0))
    times = np.linspace(0.0, 4.0, 401)
    v = sample(model, times)
    shape = np.where((times > 1.0) & (times < 3.0), 0.5 * (1.0 - np.cos(np.pi * (times - 1.0))), 0.0)
    np.testing.assert_allclose(v[:, 0], 3.0 * shape, atol=1e-12)
    np.testing.assert_allclose(v[:, 1], -1.0 * shape, atol=1e-12)
    assert np.all(v[:, 2] == 0.0)
    assert v[200, 0] == pytest.approx(3.0)  # the peak at mid-gust


def test_gusts_are_stronger_near_walls() -> None:
    def peak_at(distance: float | None) -> float:
        model = GustModel(0.0, np.random.default_rng(0), wall_gain=1.5, wall_length=0.5)
        model.add_gust(start=0.0, duration=1.0, peak=(1.0, 0.0, 0.0))
        return float(model.velocity(0.5, ORIGIN, distance)[0])

    assert peak_at(None) == pytest.approx(1.0)
    assert peak_at(0.0) == pytest.approx(2.5)
    assert peak_at(0.5) == pytest.approx(1.0 + 1.5 * math.exp(-1.0))
    assert peak_at(10.0) == pytest.approx(1.0, abs=1e-6)


def test_random_gusts_follow_profile_rate_and_ranges() -> None:
    """With the turbulence off, the wind is exactly the sum of the drawn (1 - cos) gusts."""
    intensity, rate = 0.5, 0.5
    model = GustModel(
        intensity,
        np.random.default_rng(21),
        horizontal_ratio=0.0,
        vertical_ratio=0.0,
        gust_rate=rate,
        gust_peak=(1.0, 3.0),
        gust_duration=(0.5, 2.0),
    )
    seen: dict[tuple[float, float], Gust] = {}
    dt, t_end = 0.1, 2000.0
    max_err = 0.0
    for t in np.arange(0.0, t_end, dt):
        v = model.velocity(t, ORIGIN)
        expected = np.zeros(3)
        for g in model.gusts:
            seen[(g.start, g.duration)] = g
            expected += np.array(g.peak) * one_minus_cosine(t, g.start, g.duration)
        max_err = max(max_err, float(np.abs(v - expected).max()))
    assert max_err < 1e-12
    gusts = list(seen.values())
    assert len(gusts) == pytest.approx(rate * t_end, rel=0.1)
    speeds = np.array([math.hypot(g.peak[0], g.peak[1]) for g in gusts])
    assert speeds.min() >= intensity * 1.0 and speeds.max() <= intensity * 3.0
    assert all(g.peak[2] == 0.0 for g in gusts)
    durations = np.array([g.duration for g in gusts])
    assert durations.min() >= 0.5 and durations.max() <= 2.0


def test_invalid_inputs_raise() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="intensity"):
        GustModel(-1.0, rng)
    with pytest.raises(ValueError, match="correlation_time"):
        GustModel(1.0, rng, correlation_time=0.0)
    with pytest.raises(ValueError, match="gust_peak"):
        GustModel(1.0, rng, gust_peak=(2.0, 1.0))
    model = GustModel(1.0, rng)
    model.velocity(1.0, ORIGIN)
    with pytest.raises(ValueError, match="back"):
        model.velocity(0.5, ORIGIN)
    with pytest.raises(ValueError, match="finite"):
        model.velocity(2.0, (np.nan, 0.0, 0.0))
