"""Fly the SAFMC 2013 mission once and draw it: ``docs/figures/safmc_mission.png`` (section 9.4).

The sensor-only agent ``quadrotor-safmc-sensors`` flies ``uav_envs/QuadSAFMC-v0``; the figure
shows, from above on the plan at the mission height, the true path, the agent's estimate, the
release point and where the payload came to rest, and, beside it, the height over time (truth,
estimate) with the phases. The counterpart of the thesis's Fig. 9.10 (the estimated path of the
competition flight).

Run from the repository root: ``python docs/make_safmc_figure.py [--seed 0]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

import uav_envs  # noqa: F401
from baselines.agents.base import run_agent_step
from baselines.agents.registry import make_agent
from baselines.agents.safmc import SensorSAFMCAgent
from baselines.evaluate import agent_env_kwargs, forward_release
from uav_envs.maps.plot import plot_floor_plan

OUT = Path(__file__).resolve().parent / "figures"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    env = gymnasium.make("uav_envs/QuadSAFMC-v0", **agent_env_kwargs("quadrotor-safmc-sensors", {}))
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent)
    obs, info = env.reset(seed=args.seed)
    agent.reset(args.seed)
    t, truth, est, phase = [], [], [], []
    release = None
    while True:
        action = run_agent_step(agent, obs, info)
        forward_release(agent, env)  # the agent drops on its own estimate
        obs, _, terminated, truncated, info = env.step(action)
        assert agent.last_estimate is not None
        t.append(info["t"])
        truth.append(info["state"]["position"])
        est.append(agent.last_estimate.position)
        phase.append(info["phase"])
        if release is None and info["payload_released"]:
            release = info["state"]["position"].copy()
        if terminated or truncated:
            break
    ta, p, e = np.array(t), np.array(truth), np.array(est)
    fig, (ax, axh) = plt.subplots(1, 2, figsize=(14, 5.5), gridspec_kw={"width_ratios": [1.3, 1.0]})
    plot_floor_plan(
        env.unwrapped.plan,  # type: ignore[attr-defined]
        ax=ax,
        height=1.5,
        legend=False,
        starts=("takeoff",),
        goals=("drop_target", "landing"),
        waypoints=("mission",),
    )
    ax.plot(p[:, 1], p[:, 0], "-", color="tab:blue", lw=1.6, label="true path", zorder=8)
    ax.plot(e[:, 1], e[:, 0], "--", color="tab:orange", lw=1.0, label="estimate (sensors only)", zorder=9)
    if release is not None:
        ax.plot(release[1], release[0], "v", color="k", ms=8, label="release", zorder=10)
    payload = info["payload_position"]
    ax.plot(
        payload[1],
        payload[0],
        "o",
        color="tab:red",
        ms=6,
        zorder=10,
        label=f"payload ({info['drop_error_m']:.2f} m off)",
    )
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"QuadSAFMC-v0, seed {args.seed}: {'success' if info['is_success'] else 'failure'}")
    axh.plot(ta, -p[:, 2], color="tab:blue", label="true height")
    axh.plot(ta, -e[:, 2], "--", color="tab:orange", label="estimate")
    changes = [i for i in range(1, len(phase)) if phase[i] != phase[i - 1]]
    for i in changes:
        axh.axvline(ta[i], color="0.7", lw=0.8)
        axh.text(ta[i], 1.75, phase[i], rotation=90, fontsize=7, va="top", ha="right")
    axh.axhspan(0.9, 2.1, color="0.9", zorder=0, label="window (sill, lintel)")
    axh.set_xlabel("t [s]")
    axh.set_ylabel("height of the CG [m]")
    axh.set_ylim(0.0, 2.3)
    axh.legend(loc="lower center", fontsize=8)
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "safmc_mission.png"
    fig.savefig(path, dpi=110)
    err = np.hypot(e[:, 0] - p[:, 0], e[:, 1] - p[:, 1])
    print(
        f"{path}: success {info['is_success']}, drop error {info['drop_error_m']:.3f} m, "
        f"{ta[-1]:.1f} s, horizontal estimate error RMS {np.sqrt(np.mean(err**2)):.3f} m, "
        f"max {err.max():.3f} m, height error RMS {np.sqrt(np.mean((e[:, 2] - p[:, 2]) ** 2)):.3f} m, "
        f"max {np.max(np.abs(e[:, 2] - p[:, 2])):.3f} m"
    )
    env.close()


if __name__ == "__main__":
    main()
