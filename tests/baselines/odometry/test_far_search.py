"""The heading search's far starts: scans farther apart than the fixed shifts reach (a lower scan rate).

The corridor is that of ``test_icp_corridor_search`` (two walls 3 m apart with a few doorways, a
180 degree scanner of 181 beams, 30 m range): after a turn on the spot the constant-velocity
guess has no translation, and ICP from the fixed starts (shifts up to 1 m) stays near no motion
when the scanner drove 2 m. ACES with every other scan (steps of about 2 m) loses its track that way.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import LaserLog, read_log
from baselines.odometry.__main__ import command_config
from baselines.odometry.icp import TRANSLATION_SEARCH, IcpConfig, relative
from baselines.odometry.laser_run import MotionLimits, far_starts, run_icp
from tests.baselines.odometry.laser_scenes import ROOM, cast, step
from tests.baselines.odometry.test_icp_corridor_search import HEADINGS, _last

ACES = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets" / "aces" / "aces-corrected.log.gz"


def test_far_starts_reach_the_measured_steps_and_widen_the_turns() -> None:
    # Steps of 2 m: median and 90th percentile 2 m, two shifts 0.5 m apart out to it; the turns
    # scale by 2 m / 1 m.
    got = far_starts([2.0] * 10, TRANSLATION_SEARCH, HEADINGS)
    assert got == (((1.5, 0.0), (2.0, 0.0)), (-2.0, 2.0))
    # Steps of 1.2 m lie within 1.25 times the 1 m reach: nothing added.
    assert far_starts([1.2] * 10, TRANSLATION_SEARCH, HEADINGS) is None
    # Long steps: at most four shifts, evenly out to the 90th percentile (9 m here).
    shifts, offsets = far_starts([1.0, *[9.0] * 9], TRANSLATION_SEARCH, HEADINGS) or ((), ())
    np.testing.assert_allclose([d for d, _ in shifts], [3.0, 5.0, 7.0, 9.0])
    assert all(dy == 0.0 for _, dy in shifts) and offsets == (-9.0, 9.0)
    assert far_starts([3.0] * 5, (), HEADINGS) is None  # no shifts to widen


def test_a_far_shift_finds_a_two_metre_drive_after_a_turn_that_the_fixed_ones_miss() -> None:
    poses = [(0.0, 0.0, -0.5), (0.0, 0.0, 0.0), (2.2, 0.05, 0.02)]
    true = relative(poses[1], poses[2])
    fixed = _last(IcpConfig(heading_search=HEADINGS), poses)
    assert abs(fixed.increment[0]) < 0.2  # stays near no motion, 2 m short
    shifts, offsets = far_starts([2.0, 2.1, 1.9, 2.2, 0.1, 2.4], TRANSLATION_SEARCH, HEADINGS) or ((), ())
    far = _last(
        IcpConfig(heading_search=HEADINGS + offsets, translation_search=TRANSLATION_SEARCH + shifts), poses
    )
    np.testing.assert_allclose(far.increment, true, atol=0.01)
    assert far.support > fixed.support + 20  # the drive is the better fit


def test_a_run_whose_steps_stay_within_the_fixed_reach_is_unchanged() -> None:
    # The room at full rate (0.3 m steps, turns): the far starts never engage, to the bit.
    poses = [(-1.5, -1.0, 0.3)]
    for k in range(11):
        poses.append(step(poses[-1], (0.3, 0.0, 0.08 if k % 3 else -0.2)))
    angles = np.linspace(-math.pi / 2, math.pi / 2, 181)
    ranges = np.array([np.hypot(*cast(ROOM, p, angles=angles, max_range=80.0).T) for p in poses])
    log = LaserLog(
        "room", np.arange(len(poses), dtype=float), ranges, angles, 80.0, reference=np.array(poses)
    )
    config = command_config(prior=False, search=True)
    off, on = (
        run_icp(log, config, use_odometry=False, limits=MotionLimits(), sparse_normals=True, far_search=far)
        for far in (False, True)
    )
    np.testing.assert_array_equal(off.poses, on.poses)
    np.testing.assert_allclose(on.poses[:, :2], np.array(poses)[:, :2], atol=0.01)


@pytest.mark.slow  # about 4 s: reading ACES and two runs over 60 of its scans
@pytest.mark.skipif(not ACES.is_file(), reason=f"ACES log not found at {ACES}")
def test_aces_at_half_rate_keeps_more_of_its_steps() -> None:
    """Every other ACES scan, 60 of them (about 100 m of corridors): gross errors against GMapping.

    Measured: 17 increments more than 0.5 m off GMapping's without the far starts, 8 with them.
    """
    from bench.laser_sensor_sweep import skip_scans

    full = read_log(ACES)
    half = skip_scans(full.head(400), 2)
    log = LaserLog(
        "aces/2", half.timestamps[140:], half.ranges[140:], half.angles, half.max_range,
        reference=None if half.reference is None else half.reference[140:],
    )  # fmt: skip
    assert log.reference is not None and len(log) == 60
    config = command_config(prior=False, search=True)
    gross = {}
    for far in (False, True):
        run = run_icp(
            log, config, use_odometry=False, limits=MotionLimits(), sparse_normals=True, far_search=far
        )
        ref = log.reference
        e = [
            relative(relative(ref[i - 1], ref[i]), relative(run.poses[i - 1], run.poses[i]))
            for i in range(1, 60)
        ]
        gross[far] = int(np.sum(np.hypot(*np.array(e)[:, :2].T) > 0.5))
    assert gross[True] <= gross[False] // 2
