"""The tilt diagnostic's scoring (bench/navigate_tilt.py): pure functions, no flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.navigate_tilt import tilt_score, tilt_summary


def test_tilt_score_takes_the_rms_per_axis_and_the_larger() -> None:
    n = 500  # 10 s at 50 Hz
    e = np.zeros((n, 2))
    e[:, 0] = 0.003  # roll 3 mrad throughout
    e[: n // 2, 1] = 0.008  # pitch 8 mrad over the first 5 s, level after
    s = tilt_score(e, np.linspace(0.0, 1.0, n), 0.002)
    assert s["tilt_rms_5s"] == pytest.approx(0.008)
    assert s["tilt_rms"] == pytest.approx(0.008 / math.sqrt(2.0))  # pitch's RMS over 10 s
    assert s["pos_median"] == pytest.approx(0.5) and s["pos_max"] == 1.0
    assert s["gyro_bias_error_10s"] == 0.002
    with pytest.raises(ValueError, match="matching steps"):
        tilt_score(e, np.zeros(3), 0.0)


def test_tilt_summary_counts_and_pools() -> None:
    eps = [
        dict(tilt_score(np.full((10, 2), v), np.full(10, 0.01 * k), 0.001 * k), success=k < 2)
        for k, v in enumerate((0.002, 0.004, 0.009))
    ]
    line = tilt_summary(eps)
    assert line.startswith("2/3 reached the goal")
    assert "median 4.0 mrad, mean 5.0 mrad" in line
    assert "gyro-bias error at 10 s median 1.0 mrad/s" in line
    assert tilt_summary([]) == "no episodes"
