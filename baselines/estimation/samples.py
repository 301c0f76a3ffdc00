"""When a held sensor value is a new sample: the estimators fuse each measurement once.

The environments hold a sensor's value between its samples and report each sensor's sample time
in ``info["sample_time"]``; :func:`new_sample` tells whether a reading is a new one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def new_sample(info: Mapping[str, Any], key: str, last_time: float) -> tuple[bool, float]:
    """Whether ``info["sample_time"][key]`` is a sample newer than ``last_time``.

    Sensors hold their value between samples; an agent that fuses a measurement once per sample
    asks this every step.

    Args:
        info: The step's ``info`` (or a sensor-only view of it).
        key: Observation entry, e.g. ``"laser"``.
        last_time: Sample time of the last sample used [s] (``-inf`` before the first).

    Returns:
        ``(is_new, time)`` with ``time`` the sample time to remember. Without a sample time in
        ``info`` every step counts as new and ``last_time`` is kept.
    """
    times = info.get("sample_time", {})
    t = float(times.get(key, math.nan)) if isinstance(times, Mapping) else math.nan
    if math.isnan(t):
        return True, last_time
    if t > last_time + 1e-9:
        return True, t
    return False, last_time
