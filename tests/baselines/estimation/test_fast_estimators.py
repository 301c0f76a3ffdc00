"""The faster estimators against the implementations they replaced (``reference_estimation``).

:mod:`tests.baselines.estimation.reference_estimation` is the code of commit 904608e: the wall
fits with numpy and ``fit_line``, the filters on filterpy. Here the compiled wall fits, the
written-out filters and the estimators and wrappers built on them must give the same numbers to
1e-9: on simulated scans from random poses, on random filter sequences, and in closed loop, where
the wrapper flown on the new estimator and the same wrapper flown on the reference see the same
commands and must give the same estimates, sticks and true positions at every step.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent
from baselines.agents.base import run_agent_step
from baselines.agents.registry import navigate_estimator_setup
from baselines.estimation import PositionVelocityFilter
from baselines.estimation.fast_walls import CompiledWallLocator, ScanLeveller
from baselines.wrappers import CornerEstimatedState, EstimatedVelocityCommand
from baselines.wrappers.estimated_state import corner_estimator
from tests.baselines.estimation import reference_estimation as ref

TOL = 1e-9


def _close(a: Any, b: Any, what: str) -> None:
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=0, atol=TOL, err_msg=what)


@pytest.mark.parametrize("env_id", ["uav_envs/QuadHover-v0", "uav_envs/CoaxialHover-v0"])
def test_compiled_wall_fits_match_the_numpy_fits(env_id: str) -> None:
    """Levelled points and wall fixes from scans of a flight, at perturbed guesses, both gates."""
    env = gymnasium.make(env_id)
    est = corner_estimator(env)
    # The reference levelling is LaserGeometry.level_points, the 904608e text (ref.UNCHANGED).
    fast_level, ref_level = ScanLeveller(est.laser), est.laser
    rng = np.random.default_rng(3)
    env.reset(seed=2)
    seen = fixes = 0
    for k in range(60):
        obs, _, _, _, info = env.step(rng.uniform(-0.1, 0.1, 4).astype(np.float32))
        roll, pitch = rng.normal(0.0, 0.05, 2)
        pts = fast_level.level_points(obs["laser"], roll, pitch)
        expected = ref_level.level_points(obs["laser"], roll, pitch)
        assert pts.shape == expected.shape
        _close(pts, expected, "levelled points")
        gate = 1.0 if k % 2 else 0.35
        fast = CompiledWallLocator(est.walls, gate=gate)
        slow = ref.WallLocator(est.walls, gate=gate)
        guess = info["state"]["position"][:2] + rng.normal(0.0, 0.15, 2)
        yaw = float(info["state"]["euler"][2] + rng.normal(0.0, 0.08))
        got, want = fast.locate(expected, guess, yaw), slow.locate(expected, guess, yaw)
        np.testing.assert_array_equal(got.n_points, want.n_points)
        np.testing.assert_allclose(got.distances, want.distances, rtol=0, atol=TOL, equal_nan=True)
        assert (got.yaw is None) == (want.yaw is None)
        assert (got.position is None) == (want.position is None)
        if want.yaw is not None:
            _close(got.yaw, want.yaw, "yaw")
            seen += 1
        if want.position is not None:
            _close(got.position, want.position, "position")
            fixes += 1
    # The coaxial's 4 m URG-04LX sees one of the corner's walls from most poses (docs/wrappers.md).
    assert seen > 40 and fixes >= 5, f"{seen} headings, {fixes} positions of 60 scans: too thin a comparison"


def test_compiled_wall_fit_without_points_and_with_coincident_inliers() -> None:
    """No points: nothing seen; inliers at one point: the same error as ``fit_line``."""
    walls = [
        ref.KnownWall.from_segment([0.0, 0.0], [0.0, 5.0]),
        ref.KnownWall.from_segment([5.0, 0.0], [0.0, 0.0]),
    ]
    fix = CompiledWallLocator(walls).locate(np.zeros((0, 2)), [1.0, 1.0], 0.0)
    assert fix.position is None and fix.yaw is None and np.all(np.isnan(fix.distances))
    same = np.tile([[-1.0, 0.0]], (10, 1))  # ten returns from one spot of the wall x = 0, seen from (1, 1)
    with pytest.raises(ValueError, match="coincide"):
        ref.WallLocator(walls).locate(same, [1.0, 1.0], 0.0)
    with pytest.raises(ValueError, match="coincide"):
        CompiledWallLocator(walls).locate(same, [1.0, 1.0], 0.0)


@pytest.mark.parametrize(("n_axes", "bias"), [(1, None), (2, None), (1, 0.6), (2, 0.5)])
def test_position_velocity_filter_matches_filterpy_version(n_axes: int, bias: float | None) -> None:
    """Predictions, fixes, one-direction fixes and inflation in random order."""
    rng = np.random.default_rng(n_axes + (0 if bias is None else 10))
    new = PositionVelocityFilter(0.02, n_axes=n_axes, accel_sigma=0.7, bias_sigma=bias)
    old = ref.PositionVelocityFilter(0.02, n_axes=n_axes, accel_sigma=0.7, bias_sigma=bias)
    for f in (new, old):
        f.reset(np.ones(n_axes), 0.2)
    for _ in range(300):
        a = rng.normal(0.0, 1.0, n_axes)
        new.predict(a)
        old.predict(a)
        u = rng.normal(size=n_axes)
        u /= np.linalg.norm(u)
        value, choice = float(rng.normal(1.0, 0.2)), rng.integers(4)
        if choice == 0:
            z = rng.normal(1.0, 0.1, n_axes)
            new.update(z)
            old.update(z)
        elif choice == 1:
            new.update_projection(u, value, 0.05)
            old.update_projection(u, value, 0.05)
        elif choice == 2:
            _close(new.projection_innovation(u, value, 0.05), old.projection_innovation(u, value, 0.05), "nu")
        else:
            new.inflate(u, 0.01)
            old.inflate(u, 0.01)
        for name in ("position", "velocity", "bias"):
            _close(getattr(new, name), getattr(old, name), name)
        _close(new.P, old.kf.P, "P")


def _fly_pair(
    make: Callable[[], gymnasium.Env[Any, Any]],
    use_reference: Callable[[gymnasium.Env[Any, Any]], None],
    steps: int,
    seed: int,
    compare: Callable[[Any, Any, Any, Any], None],
) -> int:
    """Fly the new and the reference stack with the same random commands; compare every step."""
    new, old = make(), make()
    use_reference(old)
    rng = np.random.default_rng(seed)
    new.reset(seed=seed)
    old.reset(seed=seed)
    for k in range(steps):
        action = np.clip(rng.normal(0.0, 0.25, 4), -1.0, 1.0).astype(np.float32)
        obs_n, _, term_n, trunc_n, info_n = new.step(action)
        obs_o, _, term_o, trunc_o, info_o = old.step(action)
        compare(new, old, (obs_n, info_n), (obs_o, info_o))
        _close(info_n["state"]["position"], info_o["state"]["position"], f"true position, step {k}")
        assert (term_n, trunc_n) == (term_o, trunc_o)
        if term_n or trunc_n:
            return k + 1
    return steps


def _reference_corner_estimator(env: EstimatedVelocityCommand, monkeypatch: pytest.MonkeyPatch) -> None:
    # The wrapper's corner estimator is the hover agent's, built in baselines.agents.hover.
    import baselines.agents.hover as hover

    with monkeypatch.context() as m:
        m.setattr(hover, "WallStateEstimator", ref.WallStateEstimator)
        env._source.estimator = corner_estimator(env.env)  # type: ignore[union-attr]
    assert isinstance(env._source.estimator, ref.WallStateEstimator)  # type: ignore[union-attr]


@pytest.mark.parametrize("env_id", ["uav_envs/QuadHover-v0", "uav_envs/CoaxialHover-v0"])
def test_corner_command_flies_as_before(env_id: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``EstimatedVelocityCommand(state="corner")``: estimate and sticks of every step (3 s of flight)."""

    def compare(new: Any, old: Any, _n: Any, _o: Any) -> None:
        for key in ("position", "velocity", "euler", "body_rates"):
            _close(new._state[key], old._state[key], key)
        _close(new.last_sticks, old.last_sticks, "sticks")

    flown = _fly_pair(
        lambda: EstimatedVelocityCommand(gymnasium.make(env_id)),
        lambda env: _reference_corner_estimator(env, monkeypatch),  # type: ignore[arg-type]
        150,
        4,
        compare,
    )
    assert flown >= 100, f"the episode ended after {flown} steps"


def test_estimated_state_observation_as_before(monkeypatch: pytest.MonkeyPatch) -> None:
    """``CornerEstimatedState``: the ``estimate`` entry of every step (float32, so equal to its rounding)."""
    import baselines.agents.hover as hover

    def reference(env: Any) -> None:
        with monkeypatch.context() as m:
            m.setattr(hover, "WallStateEstimator", ref.WallStateEstimator)
            env.estimator = corner_estimator(env.env, who="test")
        assert isinstance(env.estimator, ref.WallStateEstimator)

    def compare(_new: Any, _old: Any, n: Any, o: Any) -> None:
        np.testing.assert_allclose(n[0]["estimate"], o[0]["estimate"], rtol=0, atol=1e-6)

    assert _fly_pair(
        lambda: CornerEstimatedState(gymnasium.make("uav_envs/QuadHover-v0")), reference, 150, 5, compare
    )


@pytest.mark.parametrize(
    ("name", "env_id", "module", "attribute", "reference", "steps"),
    [
        ("quadrotor-hover-sensors", "QuadHover", "hover", "WallStateEstimator", "WallStateEstimator", 100),
        ("coaxial-hover-sensors", "CoaxialHover", "hover", "WallStateEstimator", "WallStateEstimator", 100),
        (
            "quadrotor-wallfollow-sensors",
            "QuadWallFollow",
            "wall_follow",
            "NedKalmanFilter",
            "NedKalmanFilter",
            100,
        ),
        (
            "coaxial-wallfollow-sensors",
            "CoaxialWallFollow",
            "wall_follow",
            "NedKalmanFilter",
            "NedKalmanFilter",
            100,
        ),
    ],
)
def test_sensor_agents_fly_as_before(
    name: str,
    env_id: str,
    module: str,
    attribute: str,
    reference: str,
    steps: int,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The hover agents' robust-mode estimator and the wall followers' filter: same sticks for 2 s."""
    import importlib

    mod = importlib.import_module(f"baselines.agents.{module}")
    envs = [gymnasium.make(f"uav_envs/{env_id}-v0"), gymnasium.make(f"uav_envs/{env_id}-v0")]
    agents = [make_agent(name, envs[0])]
    with monkeypatch.context() as m:
        m.setattr(mod, attribute, getattr(ref, reference))
        agents.append(make_agent(name, envs[1]))
    assert any(isinstance(v, getattr(ref, reference)) for v in vars(agents[1]).values())
    pairs = [env.reset(seed=6) for env in envs]
    for agent in agents:
        agent.reset(6)
    for k in range(steps):
        sticks = [run_agent_step(agent, obs, info) for agent, (obs, info) in zip(agents, pairs, strict=True)]
        _close(sticks[0], sticks[1], f"sticks, step {k}")
        pairs = []
        for env, s in zip(envs, sticks, strict=True):
            obs, _, _, _, info = env.step(s)
            pairs.append((obs, info))
        _close(pairs[0][1]["state"]["position"], pairs[1][1]["state"]["position"], f"true position, step {k}")
    assert agents[0].diagnostics == agents[1].diagnostics  # type: ignore[attr-defined]


@pytest.mark.parametrize("bias", [None, 0.1])
def test_ned_kalman_filter_matches_filterpy_version(bias: float | None) -> None:
    """Predictions (two step lengths), height, velocity, position and projection fixes, with the gate."""
    from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter

    config = KalmanConfig(accel_sigma=(0.3, 0.4, 0.5), bias_sigma=bias, gate=0.999)
    new, old = NedKalmanFilter(config), ref.NedKalmanFilter(config)
    rng = np.random.default_rng(7 if bias is None else 8)
    accepted = rejected = 0
    pos, vel = np.zeros(3), np.zeros(3)  # a truth the measurements come from
    for k in range(400):
        dt = 0.02 if k % 7 else 0.025
        a = rng.normal(0.0, 0.5, 3)
        pos, vel = pos + vel * dt + 0.5 * a * dt * dt, vel + a * dt
        u = a + rng.normal(0.0, 0.3, 3)
        new.predict(u, dt)
        old.predict(u, dt)
        choice = rng.integers(5)
        if choice == 0:
            h = float(-pos[2] + rng.normal(0.0, 0.1))
            results = new.update_height(h, 0.1), old.update_height(h, 0.1)
        elif choice == 1:
            v = vel[:2] + rng.normal(0.0, 0.05, 2)
            results = (
                new.update_velocity(v, (0.05, 0.08), axes=(0, 1)),
                old.update_velocity(v, (0.05, 0.08), (0, 1)),
            )
        elif choice == 2:
            p = pos + rng.normal(0.0, 0.05, 3) + (0.0 if k % 4 else 3.0)  # every fourth an outlier
            results = new.update_position(p, 0.05), old.update_position(p, 0.05)
        elif choice == 3:
            d = rng.normal(size=(2, 3))
            d /= np.linalg.norm(d, axis=1)[:, None]
            cov = np.array([[0.01, 0.002], [0.002, 0.02]])
            z = d @ pos + rng.multivariate_normal(np.zeros(2), cov)
            results = new.update_projection(d, z, cov), old.update_projection(d, z, cov)
        else:
            continue
        assert results[0] == results[1], f"gate decision, step {k}"
        accepted += results[0]
        rejected += not results[0]
        _close(new.last_nis, old.last_nis, "NIS")
        _close(new.x, old.x, f"x, step {k}")
        _close(new.P, old.P, f"P, step {k}")
        _close(new.K, old.K, f"K, step {k}")
    assert accepted > 150 and rejected > 5, (accepted, rejected)
    _close(new.F, old.F, "F")
    _close(new.B, old.B, "B")


@pytest.mark.parametrize("env_id", ["uav_envs/QuadNavigate-v0", "uav_envs/CoaxialNavigate-v0"])
def test_map_command_flies_as_before(env_id: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``EstimatedVelocityCommand(state="map")`` against its estimator as it was (filterpy, eigh) (1.6 s)."""
    import baselines.agents.navigate_sensors as ns

    def reference(env: Any) -> None:
        source = env._source
        build = source.build

        def build_reference(e: Any) -> Any:
            with monkeypatch.context() as m:
                m.setattr(ns, "NedKalmanFilter", ref.NedKalmanFilter)
                m.setattr(ns, "MapStateEstimator", ref.ReferenceMapStateEstimator)
                return build(e)

        source.build = build_reference

    def compare(new: Any, old: Any, _n: Any, _o: Any) -> None:
        assert isinstance(old._source.estimator, ref.ReferenceMapStateEstimator)
        assert isinstance(old._source.estimator.filter, ref.NedKalmanFilter)
        for key in ("position", "velocity", "euler", "body_rates"):
            _close(new._state[key], old._state[key], key)
        _close(new.last_sticks, old.last_sticks, "sticks")
        assert new._source.estimator.status == old._source.estimator.status
        fixes.append(new._source.estimator.status.fixes)

    def make() -> EstimatedVelocityCommand:
        # The wrapper flies the Navigate agent's settings; the coaxial's move each localizer position
        # to the step's time (fix_time_offset) and learn the gyro bias in a rate state
        # (tilt_rate_sigma), both of which the reference predates (it fuses the position at the
        # step it arrives and has no rate state), so both fly the settings without either.
        env = EstimatedVelocityCommand(gymnasium.make(env_id, plan_size=(8.0, 6.0)), state="map")
        config = navigate_estimator_setup(env).config
        if config.tilt_rate_sigma is not None:
            config = ns.NAVIGATE_AHRS_CONFIG
        config = dataclasses.replace(config, fix_time_offset=None)
        env._source.build = lambda e: ns.map_estimator(e, config)  # type: ignore[union-attr]
        return env

    fixes: list[int] = []
    assert _fly_pair(make, reference, 80, 1, compare) >= 60
    assert fixes[-1] > 10, f"only {fixes[-1]} localizer fixes fused: too thin a comparison"


def test_observed_directions_match_eigh() -> None:
    """The closed-form eigen-directions of the map estimator against numpy's, on random covariances."""
    from baselines.agents.navigate_sensors import _observed_directions

    rng = np.random.default_rng(11)
    covs = [np.diag([0.004, 0.004]), np.diag([0.02, 0.001]), np.array([[0.0, 0.0], [0.0, 0.0]])]
    for _ in range(300):
        a = rng.normal(size=(2, 2)) * rng.choice([0.01, 0.05, 0.2])
        covs.append(a @ a.T + np.diag(rng.uniform(0, 1e-4, 2)))
    for cov in covs:
        for limit in (0.01, 1.0):
            var, dirs = _observed_directions(cov, limit)
            w = np.linalg.eigvalsh(cov)
            _close(var, w[w <= limit], "variances")
            for lam, d in zip(var, dirs, strict=True):
                _close(cov @ np.array(d), lam * np.array(d), "eigenvector")
                assert abs(np.hypot(*d) - 1.0) < 1e-12
            if len(dirs) == 2:
                assert abs(float(np.dot(dirs[0], dirs[1]))) < 1e-12
