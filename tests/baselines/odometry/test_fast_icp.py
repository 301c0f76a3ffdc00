"""The compiled ICP against the implementation it replaced (``reference_icp``).

:mod:`tests.baselines.odometry.reference_icp` is the earlier :mod:`baselines.odometry.icp`: the
k-d tree of scipy and the numpy iterations. Here the grid's nearest neighbours must be the tree's
(the same index and distance for every query, the bound kept strictly), and the registrations, the
odometry runs and the wall follower flown on either must agree to 1e-9: on simulated scans, on the
first scans of the real logs (Intel, ACES, FR079 in ``../shared/datasets``, skipped when absent),
and in closed loop, step by step.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from scipy.spatial import cKDTree

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent, wall_follow
from baselines.agents.base import run_agent_step
from baselines.datasets import read_log
from baselines.odometry import icp, kernels, laser_run
from baselines.odometry.__main__ import GUESS_GATE, HEADING_SEARCH
from tests.baselines.odometry import reference_icp as ref
from tests.baselines.odometry.laser_scenes import CORRIDOR, ROOM, cast, step
from tests.baselines.odometry.reference_wall_follow import as_reference, nearest_structure

TOL = 1e-9
DATASETS = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets"
LOGS = {
    "intel": DATASETS / "intel" / "intel_gfs.json",
    "aces": DATASETS / "aces" / "aces-corrected.log.gz",
    "fr079": DATASETS / "fr079" / "freiburg-079-corrected.log.gz",
}
#: The wall follower's ICP settings (``WallFollowAgent.icp_config``).
AGENT = icp.IcpConfig(
    max_correspondence_distance=0.3,
    normal_neighbours=31,
    max_line_spread=0.1,
    keyframe_distance=math.inf,
    keyframe_angle=math.inf,
)


def _same_result(got: icp.IcpResult, want: Any, what: str) -> None:
    """Every field of two registrations: the integers and flags equal, the numbers within TOL."""
    assert (got.ok, got.converged, got.guarded) == (want.ok, want.converged, want.guarded), what
    assert (got.iterations, got.correspondences) == (want.iterations, want.correspondences), what
    for name in ("rotation", "translation", "rms_residual", "support"):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0, atol=TOL, err_msg=what)
    # The information scales with the pairs (1e5-1e8 here): relative to its largest entry.
    scale = max(1.0, float(np.max(np.abs(want.information))))
    np.testing.assert_allclose(
        got.information / scale, want.information / scale, rtol=0, atol=TOL, err_msg=what
    )
    assert (got.degenerate_direction is None) == (want.degenerate_direction is None), what
    if want.degenerate_direction is not None:
        np.testing.assert_allclose(
            got.degenerate_direction, want.degenerate_direction, atol=TOL, err_msg=what
        )
    if want.conditioning is not None:
        assert got.conditioning is not None, what
        np.testing.assert_allclose(got.conditioning.directions, want.conditioning.directions, atol=TOL)
        np.testing.assert_allclose(got.conditioning.ratio, want.conditioning.ratio, rtol=1e-9, atol=TOL)


# ------------------------------------------------------------------------------- nearest neighbours


@pytest.mark.parametrize("bound", [0.03, 0.3, 1.0, 3.0, 100.0])
def test_the_grid_finds_the_trees_nearest_neighbour(bound: float) -> None:
    """Scan-like points (two scans of the room) and random queries inside and far outside them."""
    rng = np.random.default_rng(7)
    points = np.concatenate([cast(ROOM, (0.0, 0.0, 0.2)), cast(ROOM, (1.0, -0.5, 2.0), noise=0.01)])
    queries = np.concatenate([points + rng.normal(0.0, 0.05, points.shape), rng.uniform(-20, 20, (2000, 2))])
    reference = icp.Reference(points, np.tile([1.0, 0.0], (len(points), 1)), np.zeros(len(points)))
    dist, idx = reference.query(queries, bound)
    want_dist, want_idx = cKDTree(points).query(queries, distance_upper_bound=bound)
    np.testing.assert_array_equal(idx, want_idx)
    np.testing.assert_array_equal(dist, want_dist)
    found = np.count_nonzero(np.isfinite(dist))
    assert found == len(queries) if bound > 50 else 0 < found < len(queries)


def test_the_bound_is_strict_and_exact_ties_are_the_trees_choice() -> None:
    """The kernel flags exact ties (lowest index); ``Reference.query`` then takes the tree's pick.

    (Registrations meet such ties on the quantised ACES ranges: scan 28 of the log test below.)
    """
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    reference = icp.Reference(points, np.tile([1.0, 0.0], (4, 1)), np.zeros(4))
    # 0.5 from the first point and from the duplicate pair; exactly 0.25 from the first point.
    queries = np.array([[0.5, 0.0], [1.5, 0.0], [0.25, 0.0], [2.0, 0.0]])
    np.testing.assert_array_equal(reference.query(queries, 0.25)[1], [4, 4, 4, 4])  # strict bound
    dist, idx = reference.query(queries, 0.6)
    want_dist, want_idx = cKDTree(points).query(queries, distance_upper_bound=0.6)
    np.testing.assert_array_equal(idx, want_idx)
    np.testing.assert_array_equal(dist, want_dist)
    np.testing.assert_array_equal(dist, [0.5, 0.5, 0.25, np.inf])
    _, raw, tied = kernels.query(*reference.grid, queries, 0.6)
    np.testing.assert_array_equal(raw, [0, 1, 0, 4])
    np.testing.assert_array_equal(tied, [True, True, False, False])


def test_an_empty_or_one_point_reference_is_searched_safely() -> None:
    one = icp.Reference(np.array([[2.0, 1.0]]), np.array([[1.0, 0.0]]), np.zeros(1))
    dist, idx = one.query(np.array([[2.0, 1.5], [40.0, 1.0]]), 1.0)
    np.testing.assert_array_equal(idx, [0, 1])
    np.testing.assert_array_equal(dist, [0.5, np.inf])
    empty = icp.Reference(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    np.testing.assert_array_equal(empty.query(np.zeros((3, 2)), 1.0)[1], [0, 0, 0])


# ------------------------------------------------------------------------------------ registrations


def _scan_pairs() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Simulated scan pairs (reference, new scan, guess): the room, noisy, and the corridor (degenerate)."""
    rng = np.random.default_rng(11)
    pairs = []
    for k in range(8):
        start = (rng.uniform(-1.5, 3.0), rng.uniform(-1.5, 2.5), rng.uniform(-math.pi, math.pi))
        inc = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2))
        scene = CORRIDOR if k % 4 == 3 else ROOM
        a = cast(scene, start, noise=0.01 * (k % 2), seed=k)
        b = cast(scene, step(start, inc), noise=0.01 * (k % 2), seed=k + 100)
        guess = np.array(inc) + rng.normal(0.0, [0.05, 0.05, 0.03])
        pairs.append((a, b, guess))
    return pairs


CONFIGS = {
    "default": icp.IcpConfig(),
    "agent": AGENT,
    "trimmed": icp.IcpConfig(trim_fraction=0.8, max_line_spread=0.2),
    "nearest_normals": icp.IcpConfig(normals="nearest", robust_scale=0.0),
    "point_to_point": icp.IcpConfig(error="point_to_point"),
}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_align_matches_the_reference_on_simulated_scans(name: str) -> None:
    cfg = CONFIGS[name]
    degenerate = 0
    for k, (a, b, guess) in enumerate(_scan_pairs()):
        got = icp.align(icp.make_reference(a, cfg), b, guess, cfg)
        want = ref.align(ref.make_reference(a, cfg), b, guess, cfg)
        _same_result(got, want, f"{name}, pair {k}")
        degenerate += want.degenerate_direction is not None
    if name in ("default", "agent"):
        assert degenerate >= 1  # the corridor: the constrained-subspace step is exercised


def _log_config(log: Any) -> tuple[icp.IcpConfig, bool]:
    """The settings ``python -m baselines.odometry`` uses on a log (odometry prior where it has one)."""
    prior = log.odometry is not None
    cfg = icp.IcpConfig(
        heading_search=() if prior else HEADING_SEARCH,
        guess_gate=GUESS_GATE if prior else (math.inf, math.inf),
    )
    return cfg, prior


@pytest.mark.parametrize("name", list(LOGS))
def test_registrations_of_the_first_40_log_scans_match_the_reference(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Consecutive scans from the odometry's guess (or none), with the default and the agent's settings.

    On ACES some moved points lie exactly as far from two reference points: the registration
    stops there and takes the tree's neighbour (counted here, so that the path is exercised).
    """
    if not LOGS[name].is_file():
        pytest.skip(f"{name} log not found at {LOGS[name].resolve()}")
    statuses: list[int] = []
    line_icp = kernels.line_icp

    def spy(*args: Any) -> Any:
        out = line_icp(*args)
        statuses.append(int(out[0]))
        return out

    monkeypatch.setattr(kernels, "line_icp", spy)
    log = read_log(LOGS[name]).head(40)
    for cfg in (icp.IcpConfig(), AGENT):
        for i in range(1, len(log)):
            a, b = log.points(i - 1), log.points(i)
            guess = (
                np.zeros(3) if log.odometry is None else icp.relative(log.odometry[i - 1], log.odometry[i])
            )
            got = icp.align(icp.make_reference(a, cfg), b, guess, cfg)
            want = ref.align(ref.make_reference(a, cfg), b, guess, cfg)
            _same_result(got, want, f"{name}, scan {i}")
    if name == "aces":
        assert statuses.count(kernels.TIED) >= 1


@pytest.mark.parametrize(
    "name",
    ["intel", "aces", pytest.param("fr079", marks=pytest.mark.slow)],  # fr079: about 4 s
)
def test_the_log_odometry_run_matches_the_reference(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The command's run (heading search, motion bound) over the first 10 scans: poses and results."""
    if not LOGS[name].is_file():
        pytest.skip(f"{name} log not found at {LOGS[name].resolve()}")
    log = read_log(LOGS[name]).head(10)
    cfg, prior = _log_config(log)
    limits = laser_run.MotionLimits(1.0, 1.0)
    got = laser_run.run_icp(log, cfg, use_odometry=prior, limits=limits)
    monkeypatch.setattr(laser_run, "Icp", ref.Icp)
    want = laser_run.run_icp(log, cfg, use_odometry=prior, limits=limits)
    np.testing.assert_allclose(got.poses, want.poses, rtol=0, atol=TOL)
    for k, (g, w) in enumerate(zip(got.results, want.results, strict=True)):
        _same_result(g, w, f"{name}, scan {k}")


# ------------------------------------------------------------------------------------- the agents


def _fly(agent_name: str, env_id: str, seed: int, steps: int, reference: bool) -> tuple[np.ndarray, Any]:
    """Sticks, filter state and true position at each step of a seeded episode."""
    env = gymnasium.make(env_id)
    agent = make_agent(agent_name, env)
    if reference:
        agent = as_reference(agent)
    else:  # the reference's steps predate the heading correction by the scans' turns
        agent.scan_heading = False
    rows = []
    try:
        obs, info = env.reset(seed=seed)
        agent.reset(seed)
        for _ in range(steps):
            sticks = run_agent_step(agent, obs, info)
            obs, _, terminated, truncated, info = env.step(sticks)
            rows.append(np.concatenate([np.asarray(sticks, float), agent.kf.x, info["state"]["position"]]))
            if terminated or truncated:
                break
    finally:
        env.close()
    return np.array(rows), agent.diagnostics


def test_the_compiled_nearest_structure_matches_the_reference() -> None:
    """Scans of the room from random poses, both sides, with and without a look-ahead shift."""
    rng = np.random.default_rng(5)
    for k in range(20):
        pts = cast(ROOM, (rng.uniform(-2.0, 4.0), rng.uniform(-1.5, 2.5), rng.uniform(-3.0, 3.0)), noise=0.01)
        pts = pts - [0.4 * (k % 2), 0.0]
        for side in ("left", "right"):
            got, want = wall_follow.nearest_structure(pts, side), nearest_structure(pts, side)
            assert got is not None and want is not None
            np.testing.assert_allclose(got[0], want[0], rtol=0, atol=TOL)
            np.testing.assert_allclose(got[1], want[1], rtol=0, atol=TOL)
    assert wall_follow.nearest_structure(np.array([[1.0, 1.0]]), "left") is None  # outside the sector
    assert nearest_structure(np.array([[1.0, 1.0]]), "left") is None
    assert wall_follow.nearest_structure(np.zeros((0, 2)), "right") is None


@pytest.mark.parametrize(
    ("agent_name", "env_id"),
    [
        ("quadrotor-wallfollow-sensors", "uav_envs/QuadWallFollow-v0"),
        ("coaxial-wallfollow-sensors", "uav_envs/CoaxialWallFollow-v0"),
    ],
)
def test_the_wall_follower_flies_as_before(agent_name: str, env_id: str) -> None:
    """The agent now and as it was (:mod:`.reference_wall_follow`, on the earlier ICP), 100 control
    steps (2 s, 80 scans) of seed 1: the sticks, the filter's state and the true position at each."""
    got, got_counts = _fly(agent_name, env_id, 1, 100, reference=False)
    want, want_counts = _fly(agent_name, env_id, 1, 100, reference=True)
    assert got.shape == want.shape == (100, got.shape[1])
    np.testing.assert_allclose(got, want, rtol=0, atol=TOL)
    assert got_counts == want_counts and want_counts["odometry_fused_scans"] > 60


def test_fusing_a_match_matches_the_reference() -> None:
    """``_fuse`` of the agent and of the reference on random matches: full, degenerate, weak, gated."""
    env = gymnasium.make("uav_envs/CoaxialWallFollow-v0")
    new, old = (
        make_agent("coaxial-wallfollow-sensors", env),
        as_reference(make_agent("coaxial-wallfollow-sensors", env)),
    )
    rng = np.random.default_rng(2)
    outcomes = set()
    for k in range(60):
        for agent in (new, old):
            agent.reset(0)
        a = rng.normal(size=(9, 9))
        x, p = rng.normal(0.0, 1.0, 9), 1e-4 * (a @ a.T + np.eye(9))
        j = rng.normal(size=(3, 3)) * [[1.0], [1.0], [0.1 + 3 * (k % 3 == 0)]]
        information = 10.0 ** rng.uniform(1, 6) * j @ j.T
        degenerate = None if k % 4 else rng.normal(size=3) / np.sqrt(3.0)
        measured = x[:2] + rng.normal(0.0, 0.02 if k % 5 else 1.0, 2)
        r_key = wall_follow.rot2(rng.uniform(-3.0, 3.0))
        for agent in (new, old):
            agent.kf.x, agent.kf.P = x, p
            agent.rejections = k % 4
            agent._fuse(measured, information, degenerate, r_key)
        np.testing.assert_allclose(new.kf.x, old.kf.x, rtol=0, atol=TOL)
        np.testing.assert_allclose(new.kf.P, old.kf.P, rtol=0, atol=TOL)
        assert new.diagnostics == old.diagnostics and new.rejections == old.rejections
        outcomes.add((new.fused_scans, new.gated_scans, new.degenerate_scans))
    # Fused, gated and not fused at all, each with and without a degenerate direction.
    assert {o[:2] for o in outcomes} == {(1, 0), (0, 1), (0, 0)} and {o[2] for o in outcomes} == {0, 1}
