"""The fast feature extraction against the earlier implementation it replaced.

:mod:`tests.baselines.features.reference_extraction` is the extraction as it was before the
speed-up. Both run on the same scans: analytic rooms with boxes, pillars, doors, dropouts and 1 %
range noise at 1081 and 180 beams, the simulator's ``lab_room`` and ``hall_pillars`` scans, and
Intel scans where the shared datasets are present. They must give the same segmentation (the
same beams in every line, the same corner pairs and convexity) and the same numbers to 1e-9.

One exception, in the noise-free scenes only: where the split put its point inside a straight
wall, the two segments on either side are exactly collinear and the cost of the boundary between
them is flat, so where each implementation moves that boundary is decided by its rounding. The
merged line is the same, but its ``pieces`` may be divided at a different point of the wall: there
the test asks for the same outer piece ends and every piece end on the line (to 1e-9), and the
corners (which are looked for near piece ends) must still be the same.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.features import Corner, LineExtractionConfig, LineSegment, extract_features, range_sigma
from tests.baselines.features import reference_extraction as ref
from tests.baselines.features.conftest import cast, rectangle

LOG = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
#: Absolute tolerance on angles [rad] and positions [m]; relative on covariances.
TOL = 1e-9


def _same_lines(
    fast: list[LineSegment], slow: list[ref.LineSegment], where: str, exact_scene: bool = False
) -> None:
    assert len(fast) == len(slow), f"{where}: {len(fast)} lines against {len(slow)}"
    for k, (a, b) in enumerate(zip(fast, slow, strict=True)):
        what = f"{where}, line {k}"
        np.testing.assert_array_equal(a.indices, b.indices, err_msg=what)
        assert a.n_points == b.n_points, what
        assert abs(a.alpha - b.alpha) <= TOL and abs(a.r - b.r) <= TOL, what
        np.testing.assert_allclose(a.covariance, b.covariance, rtol=TOL, atol=1e-18, err_msg=what)
        np.testing.assert_allclose(a.end_points, b.end_points, rtol=0.0, atol=TOL, err_msg=what)
        same = a.pieces.shape == b.pieces.shape and np.allclose(a.pieces, b.pieces, rtol=0.0, atol=TOL)
        if not same:
            assert exact_scene, f"{what}: pieces {a.pieces.tolist()} against {b.pieces.tolist()}"
            # A straight wall divided elsewhere (see the module docstring).
            np.testing.assert_allclose(a.pieces[[0, -1]], b.pieces[[0, -1]], rtol=0.0, atol=TOL, err_msg=what)
            for pieces in (a.pieces, b.pieces):
                assert np.all(np.abs(pieces @ a.normal - a.r) <= TOL), what


def _same_corners(fast: list[Corner], slow: list[ref.Corner], where: str) -> None:
    assert len(fast) == len(slow), f"{where}: {len(fast)} corners against {len(slow)}"
    for k, (a, b) in enumerate(zip(fast, slow, strict=True)):
        what = f"{where}, corner {k}"
        assert a.lines == b.lines and a.convex == b.convex, what
        np.testing.assert_allclose(a.position, b.position, rtol=0.0, atol=TOL, err_msg=what)
        assert abs(a.angle - b.angle) <= TOL and abs(a.direction - b.direction) <= TOL, what
        np.testing.assert_allclose(a.covariance, b.covariance, rtol=TOL, atol=1e-18, err_msg=what)
        np.testing.assert_allclose(a.full_covariance, b.full_covariance, rtol=TOL, atol=1e-18, err_msg=what)


def _compare(
    ranges: np.ndarray,
    angles: np.ndarray,
    sigma: np.ndarray,
    max_range: float,
    where: str,
    exact_scene: bool = False,
    **settings: float | int | bool,
) -> int:
    """Run both extractions on one scan with the same settings; returns the number of lines found.

    ``exact_scene``: noise-free returns (see the module docstring on their pieces)."""
    fast = extract_features(ranges, angles, sigma, LineExtractionConfig(max_range=max_range, **settings))
    slow = ref.extract_features(
        ranges, angles, sigma, ref.LineExtractionConfig(max_range=max_range, **settings)
    )
    _same_lines(fast[0], slow[0], where, exact_scene)
    _same_corners(fast[1], slow[1], where)
    return len(fast[0])


def _scene(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random room with boxes, pillars and a door gap; returns (segments, scanner origin)."""
    w, h = rng.uniform(4.0, 14.0), rng.uniform(3.0, 9.0)
    segs = list(rectangle(0.0, 0.0, w, h))
    # A door: the first wall loses a gap.
    g0 = rng.uniform(0.5, w - 1.5)
    a, b = segs[0]
    segs[0] = np.array([a, [g0, 0.0]])
    segs.append(np.array([[g0 + 0.9, 0.0], b]))
    for _ in range(rng.integers(0, 3)):  # boxes, some rotated
        cx, cy, s = rng.uniform(1.0, w - 1.0), rng.uniform(1.0, h - 1.0), rng.uniform(0.3, 1.2)
        box = rectangle(cx - s / 2, cy - s / 3, cx + s / 2, cy + s / 3)
        th = rng.choice([0.0, rng.uniform(0.0, math.pi)])
        c, sn = math.cos(th), math.sin(th)
        rot = np.array([[c, -sn], [sn, c]])
        segs.extend((box - [cx, cy]) @ rot.T + [cx, cy])
    for _ in range(rng.integers(0, 5)):  # pillars and legs
        cx, cy, s = rng.uniform(0.5, w - 0.5), rng.uniform(0.5, h - 0.5), rng.uniform(0.03, 0.4)
        segs.extend(rectangle(cx, cy, cx + s, cy + s))
    return np.asarray(segs), np.array([rng.uniform(0.3, w - 0.3), rng.uniform(0.3, h - 0.3)])


@pytest.mark.parametrize("beams", [1081, 180])
def test_fast_matches_reference_on_analytic_scenes(beams: int) -> None:
    rng = np.random.default_rng(20261220 + beams)
    span = math.radians(270.0) if beams == 1081 else math.pi
    angles = np.linspace(-span / 2, span / 2, beams)
    found = 0
    for trial in range(24):
        segs, origin = _scene(rng)
        heading = rng.uniform(-math.pi, math.pi)
        exact = cast(segs, origin, angles + heading, max_range=30.0)
        sigma = range_sigma(np.where(exact > 0, exact, 1.0))
        ranges = np.where(exact > 0, exact + rng.normal(0.0, 1.0, beams) * sigma, 0.0)
        ranges[rng.random(beams) < 0.02] = 0.0  # dropouts
        found += _compare(ranges, angles, sigma, 30.0, f"{beams} beams, scene {trial}")
        # The same scene without noise (exactly collinear returns, ties in the split).
        found += _compare(exact, angles, sigma, 30.0, f"{beams} beams, exact scene {trial}", exact_scene=True)
    assert found > 100  # the scenes do produce lines to compare


@pytest.mark.parametrize(
    "settings",
    [
        {"angle_sigma": 0.002},  # the angular variance term of the weights
        {"merge": False, "max_refits": 0},
        {"max_refits": 4, "absorb_points": 80, "min_points": 4},
        {"merge_max_gap": math.inf, "merge_model_sigma": (0.0, 0.0)},  # no gap test, no model error
    ],
)
def test_fast_matches_reference_with_other_settings(settings: dict[str, float | int | bool]) -> None:
    rng = np.random.default_rng(7)
    angles = np.linspace(-math.radians(135.0), math.radians(135.0), 1081)
    found = 0
    for trial in range(8):
        segs, origin = _scene(rng)
        exact = cast(segs, origin, angles + rng.uniform(-math.pi, math.pi), max_range=30.0)
        sigma = range_sigma(np.where(exact > 0, exact, 1.0))
        ranges = np.where(exact > 0, exact + rng.normal(0.0, 1.0, angles.size) * sigma, 0.0)
        found += _compare(ranges, angles, sigma, 30.0, f"{settings}, scene {trial}", **settings)
    assert found > 20


def test_fast_matches_reference_on_simulated_scans() -> None:
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)
    from baselines.agents.envinfo import laser_geometry

    for plan in ("lab_room", "hall_pillars"):
        env = gymnasium.make("uav_envs/QuadWaypoints-v0", noise=True, floor_plan=plan)
        try:
            angles = laser_geometry(env).angles
            for seed in range(3):
                obs, _ = env.reset(seed=seed)
                r = np.asarray(obs["laser"], dtype=np.float64)
                sigma = range_sigma(np.where(r > 0, r, 1.0))
                assert _compare(r, angles, sigma, 30.0, f"{plan} seed {seed}") > 3
        finally:
            env.close()


def test_fast_matches_reference_on_intel_scans() -> None:
    if not LOG.is_file():
        pytest.skip(f"the Intel log is not at {LOG} (the shared datasets are not mounted)")
    data = json.loads(LOG.read_text())["map"]
    keys = sorted(data, key=float)
    angles = np.radians(np.arange(-90.0, 90.0, 1.0))
    for key in keys[::23]:
        r = np.asarray(data[key]["range"], dtype=np.float64)
        sigma = range_sigma(np.where(r > 0, r, 1.0), 0.01, 0.01)
        _compare(r, angles, sigma, 80.0, f"Intel scan {key}")
