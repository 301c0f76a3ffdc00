"""One environment against PyFlyt: ``QuadHover-v0`` beside PyFlyt's ``QuadX-Hover-v4``.

Both are made with ``gymnasium.make`` and their default sensors (``QuadHover-v0``: the
UTM-30LX laser, the IMU and the barometer at 50 Hz control; ``QuadX-Hover-v4``: its 21-value
state vector at its default ``agent_hz`` of 40). Both are flown by the same seeded policy,
random small sticks: the centre of the action space (``QuadHover-v0``: its hover trim;
``QuadX-Hover-v4``: zero body rates and :data:`PYFLYT_THRUST`) plus a uniform draw of
:data:`AMPLITUDE` times each half-range, clipped to the space. Each timed run is :data:`STEPS`
control steps, resets after an episode's end included; the two take turns within each repeat, so
that a change of the machine's load falls on both alike. Figures, medians over the repeats:

* ``pyflyt_installed``: 1.0, or 0.0 when ``PyFlyt`` cannot be imported (then only the
  ``pyflyt_uav_*`` figures are given);
* ``pyflyt_{uav,quadx}_steps_per_s``: control steps per wall-clock second, resets included;
  ``*_cpu_steps_per_s``: per second of the process's CPU time;
* ``*_step_only_cpu_steps_per_s``: the same without the time spent in resets (PyFlyt's episodes
  end often under this policy and each reset builds a new PyBullet client);
* ``pyflyt_{uav,quadx}_reset_ms``: median wall-clock cost of one reset;
* ``pyflyt_{uav,quadx}_episodes_per_run``: median count of episode ends in a run;
* ``pyflyt_{uav,quadx}_control_hz``: control steps per simulated second, read from each
  environment's clock (``info["t"]``; PyFlyt's ``Aviary.elapsed_time``);
* ``pyflyt_speedup`` / ``pyflyt_cpu_speedup`` / ``pyflyt_step_only_cpu_speedup``: median over the
  repeats of the ratio ``QuadHover-v0`` / ``QuadX-Hover-v4`` in steps per second (wall, CPU, CPU
  without resets), against the target of :data:`TARGET`;
* ``pyflyt_sim_time_speedup`` / ``pyflyt_sim_time_cpu_speedup``: the same ratios in simulated
  seconds per second (each rate divided by its control rate: a ``QuadHover-v0`` step covers
  20 ms, a ``QuadX-Hover-v4`` step 25 ms).

PyFlyt is not a dependency: install it beside this package (``pip install --no-deps pyflyt``
plus ``numba`` and ``pettingzoo``; its ``numpy<2`` pin is not needed to run it). Run on its own with
``python -m bench.pyflyt_bench`` or through ``uav-bench --suite pyflyt``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the ids)

UAV_ID = "uav_envs/QuadHover-v0"
PYFLYT_ID = "PyFlyt/QuadX-Hover-v4"
#: Control steps in each timed run.
STEPS = 1000
#: Untimed steps before the first timed run (first-use costs, PyFlyt's numba compilation).
WARMUP = 50
#: Uniform stick noise, as a fraction of each action's half-range.
AMPLITUDE = 0.2
#: The issue's target: at least this many times PyFlyt's steps per second.
TARGET = 10.0
#: Collective thrust command of ``QuadX-Hover-v4`` (flight mode 0: body rates and thrust in
#: [0, 0.8]) the policy centres on. Mode 0 holds no altitude, so no constant thrust hovers: at 0.31
#: with zero rates the cf2x sinks about 0.5 m and climbs out of its 3 m dome after about 160 steps;
#: at 0.305 it reaches the floor after about 70.
PYFLYT_THRUST = 0.31


@dataclass(frozen=True)
class Contender:
    """One environment in the comparison.

    Attributes:
        name: Short name used in the figures' keys (``uav``, ``quadx``).
        make: Builds the environment (``gymnasium.make`` with its defaults).
        centre: Centre of the policy's sticks, shape of the action space.
        clock: Simulated time [s] of the environment, from the environment and the latest ``info``.
        quiet: Whether the C library's prints to stdout (PyBullet's ``argv[0]=`` at each connect)
            are silenced while it runs.
    """

    name: str
    make: Callable[[], gymnasium.Env[Any, Any]]
    centre: Callable[[gymnasium.Env[Any, Any]], np.ndarray]
    clock: Callable[[gymnasium.Env[Any, Any], dict[str, Any]], float]
    quiet: bool = False


@contextlib.contextmanager
def _silenced_stdout(active: bool) -> Iterator[None]:
    """Send file descriptor 1 to /dev/null (PyBullet prints from C at every connect)."""
    if not active:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(null)
        os.close(saved)


def _uav_centre(env: gymnasium.Env[Any, Any]) -> np.ndarray:
    sticks, _ = env.unwrapped.airframe.trim()  # type: ignore[attr-defined]
    return np.asarray(sticks, dtype=np.float64)


def uav_contender(**kwargs: Any) -> Contender:
    """``QuadHover-v0`` (keywords go to ``gymnasium.make``; none: the default sensors, 50 Hz)."""
    return Contender(
        name="uav",
        make=lambda: gymnasium.make(UAV_ID, **kwargs),
        centre=_uav_centre,
        clock=lambda env, info: float(info["t"]),
    )


def pyflyt_contender() -> Contender:
    """PyFlyt's ``QuadX-Hover-v4`` with its defaults (``PyFlyt.gym_envs`` must be imported)."""
    return Contender(
        name="quadx",
        make=lambda: gymnasium.make(PYFLYT_ID),
        centre=lambda env: np.array([0.0, 0.0, 0.0, PYFLYT_THRUST]),
        clock=lambda env, info: float(env.unwrapped.env.elapsed_time),  # type: ignore[attr-defined]
        quiet=True,
    )


class _Runner:
    """One contender's environment, its seeded policy and its timed runs."""

    def __init__(self, contender: Contender, seed: int, warmup: int) -> None:
        self.contender = contender
        self.rng = np.random.default_rng(seed)
        with _silenced_stdout(contender.quiet):
            self.env = contender.make()
            _, info = self.env.reset(seed=seed)
        space = self.env.action_space
        if not isinstance(space, gymnasium.spaces.Box):
            raise TypeError(f"{contender.name}: the policy needs a Box action space, got {space}")
        self.low = np.asarray(space.low, dtype=np.float64)
        self.high = np.asarray(space.high, dtype=np.float64)
        self.dtype = space.dtype
        self.centre = np.asarray(contender.centre(self.env), dtype=np.float64)
        if self.centre.shape != self.low.shape:
            raise ValueError(f"{contender.name}: centre {self.centre.shape} != action {self.low.shape}")
        self.half = AMPLITUDE * (self.high - self.low) / 2.0
        # One step on the environment's clock gives the control period.
        t0 = contender.clock(self.env, info)
        with _silenced_stdout(contender.quiet):
            info = self.env.step(self._actions(1)[0])[4]
        self.control_hz = 1.0 / (contender.clock(self.env, info) - t0)
        self.run(max(warmup, 1), seed=seed)

    def _actions(self, steps: int) -> np.ndarray:
        noise = self.rng.uniform(-1.0, 1.0, size=(steps, *self.low.shape))
        return np.clip(self.centre + self.half * noise, self.low, self.high).astype(self.dtype)

    def run(self, steps: int, seed: int) -> dict[str, float]:
        """Reset with ``seed`` (timed apart) and run ``steps`` control steps.

        Returns:
            ``wall``, ``cpu`` [s] of the steps with the resets after episode ends, ``reset_wall``
            and ``reset_cpu`` [s] of those resets, ``episodes`` (their count) and ``reset_ms``
            (the median wall-clock cost of a reset, the seeded one included).
        """
        actions = self._actions(steps)
        resets: list[tuple[float, float]] = []
        env = self.env
        with _silenced_stdout(self.contender.quiet):
            r0, c0 = time.perf_counter(), time.process_time()
            env.reset(seed=seed)
            first = (time.perf_counter() - r0, time.process_time() - c0)
            t0, c0 = time.perf_counter(), time.process_time()
            for a in actions:
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    r0, rc = time.perf_counter(), time.process_time()
                    env.reset()
                    resets.append((time.perf_counter() - r0, time.process_time() - rc))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return {
            "wall": wall,
            "cpu": max(cpu, 1e-9),
            "reset_wall": sum(w for w, _ in resets),
            "reset_cpu": sum(c for _, c in resets),
            "episodes": float(len(resets)),
            "reset_ms": 1e3 * statistics.median([first[0]] + [w for w, _ in resets]),
        }

    def close(self) -> None:
        with _silenced_stdout(self.contender.quiet):
            self.env.close()


def compare(
    repeats: int = 5,
    steps: int = STEPS,
    warmup: int = WARMUP,
    contenders: tuple[Contender, ...] | None = None,
) -> dict[str, float]:
    """Time the contenders in turns and give each one's figures and, for two, their ratios.

    Args:
        repeats: Timed runs per contender (each median is over these).
        steps: Control steps per timed run.
        warmup: Untimed steps before the first run.
        contenders: The environments, the first the one whose ratio to the second is given
            (default: ``QuadHover-v0`` and, when ``PyFlyt`` imports, ``QuadX-Hover-v4``).

    Returns:
        ``{name: figure}`` as listed in the module docstring.
    """
    if repeats < 1 or steps < 1:
        raise ValueError(f"repeats and steps must be at least 1, got {repeats} and {steps}")
    if contenders is None:
        contenders = (uav_contender(),) + ((pyflyt_contender(),) if _import_pyflyt() else ())
    runners = [_Runner(c, seed=0, warmup=warmup) for c in contenders]
    runs: list[list[dict[str, float]]] = [[] for _ in runners]
    try:
        for r in range(repeats):
            for runner, out in zip(runners, runs, strict=True):
                out.append(runner.run(steps, seed=r))
    finally:
        for runner in runners:
            runner.close()
    figures: dict[str, float] = {}
    rates: list[dict[str, list[float]]] = []
    for runner, out in zip(runners, runs, strict=True):
        name = f"pyflyt_{runner.contender.name}"
        rate = {
            "wall": [steps / o["wall"] for o in out],
            "cpu": [steps / o["cpu"] for o in out],
            "step_only_cpu": [steps / max(o["cpu"] - o["reset_cpu"], 1e-9) for o in out],
        }
        rates.append(rate)
        figures[f"{name}_steps_per_s"] = statistics.median(rate["wall"])
        figures[f"{name}_cpu_steps_per_s"] = statistics.median(rate["cpu"])
        figures[f"{name}_step_only_cpu_steps_per_s"] = statistics.median(rate["step_only_cpu"])
        figures[f"{name}_reset_ms"] = statistics.median(o["reset_ms"] for o in out)
        figures[f"{name}_episodes_per_run"] = statistics.median(o["episodes"] for o in out)
        figures[f"{name}_control_hz"] = runner.control_hz
    if len(runners) == 2:
        (a, b), (ra, rb) = runners, rates
        for kind, key in (("wall", ""), ("cpu", "cpu_"), ("step_only_cpu", "step_only_cpu_")):
            ratios = [x / y for x, y in zip(ra[kind], rb[kind], strict=True)]
            figures[f"pyflyt_{key}speedup"] = statistics.median(ratios)
        per_second = b.control_hz / a.control_hz  # steps/s -> simulated s/s, ratio of the two
        figures["pyflyt_sim_time_speedup"] = figures["pyflyt_speedup"] * per_second
        figures["pyflyt_sim_time_cpu_speedup"] = figures["pyflyt_cpu_speedup"] * per_second
    return figures


def _import_pyflyt() -> bool:
    """Import ``PyFlyt.gym_envs`` (which registers its ids); ``False`` when it is not installed."""
    try:
        with _silenced_stdout(True):
            importlib.import_module("PyFlyt.gym_envs")
    except ImportError:
        return False
    return True


def summary(figures: dict[str, float]) -> str:
    """One line: the ratio against the target, or that PyFlyt is not installed."""
    if not figures.get("pyflyt_installed"):
        return (
            f"PyFlyt is not installed: no {PYFLYT_ID} figures "
            f"(QuadHover-v0 alone: {figures['pyflyt_uav_steps_per_s']:.0f} steps/s)"
        )
    return (
        f"QuadHover-v0 ({figures['pyflyt_uav_control_hz']:.0f} Hz) is "
        f"{figures['pyflyt_speedup']:.2f} times {PYFLYT_ID} ({figures['pyflyt_quadx_control_hz']:.0f} Hz) "
        f"in steps/s (CPU {figures['pyflyt_cpu_speedup']:.2f}, CPU without resets "
        f"{figures['pyflyt_step_only_cpu_speedup']:.2f}), {figures['pyflyt_sim_time_speedup']:.2f} in "
        f"simulated seconds per second; target at least {TARGET:g}"
    )


def benchmarks(repeats: int = 5, steps: int = STEPS, warmup: int = WARMUP) -> dict[str, float]:
    """The suite's figures (printing :func:`summary`); without PyFlyt only ``QuadHover-v0``'s.

    Args:
        repeats: Timed runs each median is taken over.
        steps: Control steps per timed run.
        warmup: Untimed steps before the first run.

    Returns:
        ``{name: figure}`` with ``pyflyt_installed`` 1.0 or 0.0.
    """
    installed = _import_pyflyt()
    contenders = (uav_contender(),) + ((pyflyt_contender(),) if installed else ())
    figures = {"pyflyt_installed": float(installed)}
    figures.update(compare(repeats, steps, warmup, contenders))
    print(summary(figures))
    return figures


def _main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.pyflyt_bench", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per median (default 5)")
    parser.add_argument("--steps", type=int, default=STEPS, help=f"steps per run (default {STEPS})")
    args = parser.parse_args()
    if args.repeats < 1 or args.steps < 1:
        parser.error(f"--repeats and --steps must be at least 1, got {args.repeats} and {args.steps}")
    for key, value in benchmarks(args.repeats, args.steps).items():
        print(f"{key:<40} {value:12.3f}")


if __name__ == "__main__":
    _main()
