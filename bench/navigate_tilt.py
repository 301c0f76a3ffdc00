"""The roll and pitch the coaxial's sensor-only Navigate agent flies on, against the truth.

Flies ``coaxial-navigate-sensors`` on the cases of :mod:`bench.navigate_variety` (the same plans,
seeds and episode limit, flown as that script flies them) and scores, per episode, besides success:
the RMS of the error of the roll and pitch the loops fly on (the larger axis, over the flight and
over its first 5 s), the gyro-bias error of the estimator at 10 s (the IMU's true ``gyroscope.bias``
against :meth:`~baselines.agents.navigate_sensors.MapStateEstimator.gyro_bias_estimate`, the larger
axis) and the horizontal position error. The truth (``info["state"]``, the IMU's bias) is read here
only to score; the agent never sees it. A diagnostic of the tilt filter (docs/evaluation.md,
Navigate), not a result of an agent.

Usage::

    python -m bench.navigate_tilt --seeds 500-503 \
        --groups generated,sizes,open,cluttered,packaged,doors,corners
    python -m bench.navigate_tilt --groups doors --seeds 503 --only door1.0 --no-rate-state

``--no-rate-state`` flies :data:`~baselines.agents.navigate_sensors.NAVIGATE_AHRS_CONFIG` (the
registered settings without the gyro-bias rate state) instead of the registered settings.

The scoring (:func:`tilt_score`, :func:`tilt_summary`) is pure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.navigate_variety import Case, add_case_arguments, case_env, selected_cases, use_no_rate_state

#: Steps per second of the Navigate tasks (50 Hz control).
RATE_HZ = 50.0


def tilt_score(
    tilt_error: np.ndarray, position_error: np.ndarray, gyro_bias_error_10s: float
) -> dict[str, float]:
    """One episode's tilt scores.

    Args:
        tilt_error: Roll and pitch flown on minus the truth per step [rad], shape ``(n, 2)``.
        position_error: Horizontal position error per step [m], shape ``(n,)``.
        gyro_bias_error_10s: Largest axis of the gyro-bias error at 10 s (or the last step) [rad/s].

    Returns:
        ``tilt_rms`` and ``tilt_rms_5s`` [rad] (RMS per axis, the larger), ``pos_median``,
        ``pos_max`` [m], ``gyro_bias_error_10s`` [rad/s].

    Raises:
        ValueError: On an empty episode or mismatched shapes.
    """
    e = np.asarray(tilt_error, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(position_error, dtype=np.float64).reshape(-1)
    if len(e) == 0 or len(p) != len(e):
        raise ValueError(f"tilt_score: need n >= 1 matching steps, got {len(e)} and {len(p)}")
    first = e[: int(5.0 * RATE_HZ)]
    return {
        "tilt_rms": float(np.sqrt(np.mean(e * e, axis=0)).max()),
        "tilt_rms_5s": float(np.sqrt(np.mean(first * first, axis=0)).max()),
        "pos_median": float(np.median(p)),
        "pos_max": float(p.max()),
        "gyro_bias_error_10s": float(gyro_bias_error_10s),
    }


def tilt_summary(episodes: Sequence[dict[str, Any]]) -> str:
    """One line over the episodes: successes, the tilt error's median and mean, the first 5 s's
    median, the gyro-bias error's median (mrad and mrad/s) and the median of the position medians."""
    if not episodes:
        return "no episodes"
    s = sum(bool(e["success"]) for e in episodes)
    t = [e["tilt_rms"] for e in episodes]
    return (
        f"{s}/{len(episodes)} reached the goal; roll/pitch error flown on, RMS: median "
        f"{1e3 * float(np.median(t)):.1f} mrad, mean {1e3 * float(np.mean(t)):.1f} mrad, first 5 s median "
        f"{1e3 * float(np.median([e['tilt_rms_5s'] for e in episodes])):.1f} mrad; gyro-bias error at 10 s "
        f"median {1e3 * float(np.median([e['gyro_bias_error_10s'] for e in episodes])):.1f} mrad/s; "
        f"position error median of medians {float(np.median([e['pos_median'] for e in episodes])):.3f} m"
    )


def fly(case: Case, no_rate_state: bool = False) -> dict[str, Any]:
    """Fly one case with ``coaxial-navigate-sensors``; its :func:`tilt_score` with name and outcome.
    ``no_rate_state`` flies it on :data:`~baselines.agents.navigate_sensors.NAVIGATE_AHRS_CONFIG`
    (without the registered gyro-bias rate state)."""
    from baselines.agents import make_agent
    from baselines.agents.base import run_agent_step

    env = case_env(case, "uav_envs/CoaxialNavigate-v0")
    try:
        agent: Any = make_agent("coaxial-navigate-sensors", env)
        if no_rate_state:
            use_no_rate_state(agent)
        obs, info = env.reset(seed=case.seed)
        agent.reset(seed=case.seed)
        true_bias = np.asarray(env.unwrapped.suite.sensors["imu"].gyroscope.bias[:2], float)  # type: ignore[attr-defined]
        tilt, pos, bias = [], [], []
        collision = False
        while True:
            obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
            state, last = info["state"], agent.last_estimate
            tilt.append(np.asarray(last.euler[:2]) - np.asarray(state["euler"][:2]))
            pos.append(float(np.hypot(*(np.asarray(state["position"][:2]) - last.position[:2]))))
            est = agent.estimator
            # An estimator without the rate state (before it) holds the bias in the tilt filter only.
            learnt = getattr(est, "gyro_bias_estimate", None)
            bias.append(learnt() if learnt is not None else np.asarray(est.tilt.bias, float).copy())
            collision = collision or bool(
                info.get("collision") or info.get("out_of_bounds") or info.get("crash_reason")
            )
            if terminated or truncated:
                break
        at10 = bias[min(len(bias) - 1, int(10.0 * RATE_HZ))]
        score = tilt_score(np.array(tilt), np.array(pos), float(np.abs(at10 - true_bias).max()))
        score.update(
            name=case.name,
            success=bool(info.get("is_success", False)),
            collision=collision,
            t_end=float(info.get("t", 0.0)),
            gyro_bias_true=float(np.abs(true_bias).max()),
        )
        return score
    finally:
        env.close()


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_case_arguments(p)
    p.add_argument("--json", type=Path, default=None, help="write every episode's scores here")
    p.add_argument(
        "--no-rate-state",
        action="store_true",
        help="fly NAVIGATE_AHRS_CONFIG (without the registered gyro-bias rate state)",
    )
    args = p.parse_args(argv)
    cases = selected_cases(args)
    t0 = time.perf_counter()
    results = []
    for case in cases:
        s = fly(case, args.no_rate_state)
        results.append(s)
        print(
            f"{s['name']:14s} {'reached' if s['success'] else 'lost   '} {s['t_end']:5.1f} s  roll/pitch "
            f"{1e3 * s['tilt_rms']:5.1f} mrad (first 5 s {1e3 * s['tilt_rms_5s']:5.1f})  gyro bias at 10 s "
            f"{1e3 * s['gyro_bias_error_10s']:4.1f} of {1e3 * s['gyro_bias_true']:4.1f} mrad/s  position "
            f"{s['pos_median']:.3f} / {s['pos_max']:.2f} m",
            file=sys.stderr,
            flush=True,
        )
    print(tilt_summary(results))
    print(f"{len(results)} episodes in {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        args.json.write_text(json.dumps({"episodes": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
