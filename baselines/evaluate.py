"""``uav-evaluate``: fly a classical agent in a registered environment and report how well it flew.

Example (a bare ``uav-evaluate`` flies the coaxial helicopter's sensor-only corner hover)::

    uav-evaluate --env uav_envs/QuadHover-v0 --agent quadrotor-hover-sensors --episodes 3 \\
        --duration 60 --json hover.json --plot hover.png

It prints a table of per-episode metrics and their summary (:mod:`baselines.metrics`) and writes
files only when asked: a top-down trajectory plot (``--plot``, :mod:`baselines.plotting`), a JSON
file ``{"env_id", "agent", "episodes": [...], "summary": {...}}`` (``--json``) and a video of the
first episode (``--video``: frames of ``render_mode="rgb_array"``, streamed to OpenCV's writer as
they are rendered). Every option is checked, and every output path tried, before the first
episode: bad input is one line on stderr and exit status 2. Sensor-only agents get ``info``
without the ground truth (:func:`baselines.agents.run_agent_step`); the metrics are computed
from the ground truth the environment reports.

See ``docs/evaluation.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the environments)
from baselines import metrics
from baselines.agents import AGENTS, Agent, AgentError, agent_spec, default_agent, make_agent, run_agent_step
from baselines.cli import OutputPathError, check_output_path, partial_path, plot_suffixes
from baselines.planning.grid import PlanningError

#: What a bare ``uav-evaluate`` flies: the thesis's coaxial corner hover (section 4.7).
DEFAULT_ENV = "uav_envs/CoaxialHover-v0"


class EvaluationError(ValueError):
    """Bad command-line input (unknown environment, agent or option value)."""


class FrameSink(Protocol):
    """Where :func:`run_episode` puts rendered frames: a list, or a :class:`VideoStream`."""

    def append(self, frame: np.ndarray, /) -> None:
        """Take one RGB frame ``(H, W, 3) uint8``."""


#: Containers OpenCV writes with the ``mp4v`` codec (``--video``).
VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".m4v", ".mov", ".avi", ".mkv")


@dataclass
class EpisodeLog:
    """Ground truth and outcome of one episode.

    Attributes:
        seed: Reset seed.
        t: Times [s], shape ``(n,)``.
        position: NED positions [m], shape ``(n, 3)``.
        velocity: NED velocities [m/s], shape ``(n, 3)``.
        episode_return: Sum of rewards.
        success: ``info["is_success"]`` at the end (False where the task has none).
        collision: Whether it crashed or left the bounds.
        crash_reason: The environment's reason, ``""`` if none.
        terminated: Whether the episode terminated (rather than hit the time limit).
        goal: Goal point NED [m] at the end, or ``None``.
        reference: Reference path NED ``(k, 3)`` [m], or ``None``.
        walls: With a reference path, the plan's wall faces at its height ``(m, 2, 2)`` [m].
        corners: With a reference path, their corners ``(c, 3)`` [m].
        plan_use: The starts, goals and paths of the plan the task flies, or ``None``.
        diagnostics: The agent's ``diagnostics`` at the end of the episode (for the corner-hover
            agents the wall-fix counters: fixes fused and rejected, inertial holds [s]), or empty.
        mission: The task's own outcome figures of :data:`MISSION_KEYS` in the last ``info``
            (the SAFMC mission's drop error and flags), as numbers.
    """

    seed: int
    t: list[float] = field(default_factory=list)
    position: list[np.ndarray] = field(default_factory=list)
    velocity: list[np.ndarray] = field(default_factory=list)
    episode_return: float = 0.0
    success: bool = False
    collision: bool = False
    crash_reason: str = ""
    terminated: bool = False
    goal: np.ndarray | None = None
    reference: np.ndarray | None = None
    walls: np.ndarray | None = None
    corners: np.ndarray | None = None
    plan_use: Any = None
    diagnostics: dict[str, Any] = field(default_factory=dict)
    mission: dict[str, float] = field(default_factory=dict)

    def record(self, info: dict[str, Any]) -> None:
        """Append one step's ground truth."""
        st = info["state"]
        self.t.append(float(info["t"]))
        self.position.append(np.asarray(st["position"], dtype=np.float64))
        self.velocity.append(np.asarray(st["velocity"], dtype=np.float64))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t (n,), position (n, 3), velocity (n, 3))``."""
        return np.array(self.t), np.array(self.position), np.array(self.velocity)


#: Keys of the last ``info`` recorded as per-episode figures where a task reports them (the
#: SAFMC mission: drop error [m], ``inf`` when the payload never came to rest; its flags).
MISSION_KEYS: tuple[str, ...] = ("drop_error_m", "payload_released", "payload_landed", "window_passed")


def task_kind(env: gymnasium.Env[Any, Any]) -> str:
    """The task kind of an environment (``"hover"``, ``"waypoints"``, ``"wall_follow"``).

    Raises:
        EvaluationError: If its task is none of these.
    """
    name = getattr(getattr(env.unwrapped, "task", None), "name", None)
    if name not in metrics.TASK_KINDS:
        raise EvaluationError(f"cannot evaluate task {name!r}; known task kinds: {metrics.TASK_KINDS}")
    return str(name)


def forward_release(agent: Agent, env: gymnasium.Env[Any, Any]) -> bool:
    """Release the payload if the agent asked to with its last ``act`` (:meth:`Agent.release_requested`).

    Call it between the agent's ``act`` and ``env.step``: the payload leaves from the state the
    agent acted on, as with :class:`uav_envs.envs.PayloadReleaseAction`.

    Returns:
        Whether the agent asked.

    Raises:
        AgentError: If it asks and ``env.unwrapped`` has no ``release_payload()``.
    """
    request = getattr(agent, "release_requested", None)
    if request is None or not request():
        return False
    release = getattr(env.unwrapped, "release_payload", None)
    if release is None:
        raise AgentError(
            f"agent {agent.name or type(agent).__name__} asks to release a payload but "
            f"{type(env.unwrapped).__name__} has no release_payload()"
        )
    release()
    return True


def agent_env_kwargs(agent_name: str, env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """``env_kwargs`` with the keyword arguments the agent needs (:attr:`AgentSpec.env_kwargs
    <baselines.agents.registry.AgentSpec.env_kwargs>`) added.

    Raises:
        AgentError: For an unknown agent name.
        EvaluationError: If ``env_kwargs`` sets one of them to another value.
    """
    kwargs = dict(env_kwargs or {})
    if agent_name.startswith("sb3:"):
        return kwargs
    for key, value in agent_spec(agent_name).env_kwargs.items():
        if key in kwargs and kwargs[key] != value:
            raise EvaluationError(
                f"--env-kwargs: agent {agent_name!r} needs {key}={value!r}, got {key}={kwargs[key]!r}"
            )
        kwargs[key] = value
    return kwargs


def run_episode(
    env: gymnasium.Env[Any, Any],
    agent: Agent,
    seed: int,
    frames: FrameSink | None = None,
    every: int = 1,
    on_step: Callable[[], None] | None = None,
) -> EpisodeLog:
    """Fly one episode.

    Args:
        env: The environment.
        agent: The agent (sensor-only agents get no ``info["state"]``); its release requests are
            forwarded to the environment (:func:`forward_release`).
        seed: Reset seed.
        frames: If given (a list, or a :class:`VideoStream` that writes each frame at once),
            rendered frames are appended (``render_mode="rgb_array"``).
        every: Render every this many steps.
        on_step: Called after every step (a progress bar's update).

    Returns:
        The :class:`EpisodeLog`.
    """
    log = EpisodeLog(seed)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    log.record(info)
    task = env.unwrapped.task  # type: ignore[attr-defined]
    log.plan_use = getattr(env.unwrapped, "plan_use", None)
    path = task.path()
    log.reference = None if path is None else np.asarray(path, dtype=np.float64)
    if log.reference is not None:  # the faces at flight height, for the wall-distance error
        plan = env.unwrapped.plan  # type: ignore[attr-defined]
        height = -float(log.reference[0, 2])
        log.walls, log.corners = plan.wall_lines(height), plan.corners(height)
    step = 0
    while True:
        action = run_agent_step(agent, obs, info)
        forward_release(agent, env)
        obs, reward, terminated, truncated, info = env.step(action)
        log.episode_return += float(reward)
        log.record(info)
        if info.get("collision") or info.get("out_of_bounds") or info.get("crash_reason"):
            log.collision = True
            log.crash_reason = str(info.get("crash_reason") or "out of bounds")
        if frames is not None and step % every == 0:
            frame = env.render()
            if frame is not None:
                frames.append(np.asarray(frame))
        step += 1
        if on_step is not None:
            on_step()
        if terminated or truncated:
            log.terminated = bool(terminated)
            break
    log.success = bool(info.get("is_success", False))
    for key in MISSION_KEYS:
        if key in info:
            log.mission[key] = float(info[key])
    log.diagnostics = dict(getattr(agent, "diagnostics", None) or {})
    goal = task.goal_point()
    log.goal = None if goal is None else np.asarray(goal, dtype=np.float64)
    return log


def log_metrics(kind: str, log: EpisodeLog, settle_time: float = metrics.SETTLE_TIME) -> dict[str, Any]:
    """Per-episode metrics of a log (see :func:`baselines.metrics.episode_metrics`)."""
    t, p, v = log.arrays()
    out: dict[str, Any] = {"seed": log.seed, "steps": len(t) - 1}
    out.update(
        metrics.episode_metrics(
            kind,
            t,
            p,
            v,
            goal=log.goal,
            reference_path=log.reference,
            walls=log.walls,
            corners=log.corners,
            settle_time=settle_time,
        )
    )
    out["return"] = log.episode_return
    out["success"] = log.success
    out["collision"] = log.collision
    out["crash_reason"] = log.crash_reason
    out.update(log.mission)
    if "drop_error_m" in log.mission:  # the summary then gives the mean and the largest
        out["max_drop_error_m"] = log.mission["drop_error_m"]
    # The agent's own counters, as numbers (``agent_wall_fix_rejected``, ``agent_longest_inertial_hold_s``).
    for key, value in log.diagnostics.items():
        if isinstance(value, bool | int | float):
            out[f"agent_{key}"] = value
    return out


class VideoStream:
    """An ``mp4v`` video written frame by frame as the frames come (nothing kept in memory).

    The writer opens on the first frame, whose size fixes the video's. The frames go to a
    temporary file beside ``path`` (:func:`baselines.cli.partial_path`); :meth:`finish` ends
    the video there and :meth:`commit` moves it onto ``path``, so that a run that fails or is
    interrupted before it commits leaves any earlier file at ``path`` as it was (:meth:`abort`
    removes the partial file). Use as a context manager (an exception aborts, else it
    commits), or call :meth:`close` (finish and commit).

    Args:
        path: Output file, one of :data:`VIDEO_SUFFIXES` (its folder is created).
        fps: Frames per second [1/s].

    Raises:
        EvaluationError: On the first frame if OpenCV cannot open the file.
    """

    def __init__(self, path: str | Path, fps: float) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.n_frames = 0
        self._writer: Any = None
        self._partial: Path | None = None

    def append(self, frame: np.ndarray) -> None:
        """Write one RGB frame ``(H, W, 3)`` (or RGBA) ``uint8``."""
        import cv2

        image = np.asarray(frame)
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._partial = partial_path(self.path)
            h, w = image.shape[:2]
            writer = cv2.VideoWriter(str(self._partial), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, (w, h))
            if not writer.isOpened():
                self.abort()
                raise EvaluationError(f"OpenCV cannot write a video to {self.path}")
            self._writer = writer
        self._writer.write(cv2.cvtColor(np.ascontiguousarray(image[:, :, :3]), cv2.COLOR_RGB2BGR))
        self.n_frames += 1

    def finish(self) -> None:
        """End the video in its temporary file (idempotent)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def commit(self) -> None:
        """Finish and move the video onto :attr:`path` (idempotent; nothing without a frame)."""
        self.finish()
        if self._partial is not None:
            os.replace(self._partial, self.path)
            self._partial = None

    def close(self) -> None:
        """:meth:`commit`."""
        self.commit()

    def abort(self) -> None:
        """Stop and remove the partial file; :attr:`path` keeps what it held (idempotent)."""
        self.finish()
        if self._partial is not None:
            self._partial.unlink(missing_ok=True)
            self._partial = None

    def __enter__(self) -> VideoStream:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def write_video(frames: Sequence[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write RGB frames ``(H, W, 3) uint8`` to a video file with OpenCV (:class:`VideoStream`).

    Raises:
        EvaluationError: If there are no frames or OpenCV cannot open the file.
    """
    if not frames:
        raise EvaluationError("no frames to write: the environment rendered nothing")
    with VideoStream(path, fps) as stream:
        for frame in frames:
            stream.append(frame)
    return stream.path


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


_TABLE_KEYS: tuple[tuple[str, str, str], ...] = (
    ("rms_position_error_m", "rms err [m]", "{:.3f}"),
    ("max_position_error_m", "max err [m]", "{:.3f}"),
    ("rms_height_error_m", "rms h err [m]", "{:.3f}"),
    ("mean_speed_mps", "speed [m/s]", "{:.2f}"),
    ("duration_s", "time [s]", "{:.1f}"),
    ("return", "return", "{:.1f}"),
    ("drop_error_m", "drop err [m]", "{:.3f}"),
)


def format_table(episodes: Sequence[dict[str, Any]], summary: dict[str, Any]) -> str:
    """A plain-text table: one row per episode and a summary row."""
    keys = [k for k in _TABLE_KEYS if any(k[0] in e for e in episodes)]
    head = ["episode", "seed"] + [k[1] for k in keys] + ["success", "collision"]
    rows: list[list[str]] = []

    def fmt(key: tuple[str, str, str], value: Any) -> str:
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            return "-"
        return key[2].format(value)

    for i, e in enumerate(episodes):
        row = [str(i), str(e.get("seed", ""))] + [fmt(k, e.get(k[0])) for k in keys]
        row += [
            "yes" if e.get("success") else "no",
            e.get("crash_reason") or ("yes" if e.get("collision") else "no"),
        ]
        rows.append(row)
    srow = ["summary", ""] + [fmt(k, summary.get(k[0])) for k in keys]
    srow += [f"{summary['success_rate']:.0%}", f"{summary['collision_rate']:.0%}"]
    rows.append(srow)
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    for r in rows[:-1]:
        lines.append("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))
    lines.append("  ".join("-" * w for w in widths))
    lines.append("  ".join(c.rjust(w) for c, w in zip(rows[-1], widths, strict=True)))
    return "\n".join(lines)


def list_agents() -> str:
    """A table of the registered agents: a header, then one line per agent with its name, what it
    measures, its airframe, task and default environment, and what it does; columns aligned."""
    head = ("agent", "measures", "airframe", "task", "environment", "description")
    rows = [(s.name, s.measures, s.airframe, s.task, s.env_id, s.description) for s in AGENTS.values()]
    widths = [max(len(r[i]) for r in (head, *rows)) for i in range(len(head) - 1)]

    def line(r: Sequence[str]) -> str:
        return "  ".join([*(c.ljust(w) for c, w in zip(r, widths, strict=False)), r[-1]]).rstrip()

    return "\n".join([line(head), line(["-" * w for w in widths] + ["-" * len(head[-1])]), *map(line, rows)])


def no_agent_message(env_id: str, env_kwargs: dict[str, Any] | None = None) -> str:
    """Why ``env_id`` has no default agent, and which registered agents fly what.

    Built from the registry (:data:`baselines.agents.AGENTS`): the agents that fly the
    environment's task on its airframe if there are any, else what the registered agents fly.

    Args:
        env_id: A registered id with no agent registered for it.
        env_kwargs: Its keyword arguments (to build it and read its task and airframe).

    Raises:
        EvaluationError: If the environment rejects ``env_kwargs``.
    """
    from baselines.agents import envinfo

    try:
        env = gymnasium.make(env_id, **(env_kwargs or {}))
    except (TypeError, ValueError) as exc:  # an unknown keyword or a bad value of one
        raise EvaluationError(f"{env_id} rejected the keyword arguments {env_kwargs}: {exc}") from exc
    try:
        own_task = getattr(env.unwrapped, "task", None)
        if own_task is None:
            raise EvaluationError(
                f"{env_id} is not an environment of this suite (it has no task); the agents fly "
                f"{', '.join(suite_ids())}"
            )
        task = str(getattr(own_task, "name", "?"))
        airframe = envinfo.airframe_name(env)
    finally:
        env.close()
    fits = [s.name for s in AGENTS.values() if s.task == task and s.airframe == airframe]
    if fits:
        return (
            f"no agent is registered with {env_id} as its environment; agents that fly its task "
            f"{task!r} on the {airframe}: {', '.join(fits)} (pass one with --agent)"
        )
    flown: dict[str, list[str]] = {}
    for s in AGENTS.values():
        if s.airframe not in flown.setdefault(s.task, []):
            flown[s.task].append(s.airframe)
    listing = "; ".join(f"{t} ({', '.join(a)})" for t, a in flown.items())
    return (
        f"no registered agent flies {env_id}, task {task!r} on the {airframe}; the registered agents "
        f"fly these tasks (airframes): {listing}; see --list-agents"
    )


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``uav-evaluate``."""
    p = argparse.ArgumentParser(
        prog="uav-evaluate",
        description="Fly a classical agent in a uav_envs environment and report its metrics.",
    )
    p.add_argument("--env", default=None, help=f"registered environment id (default {DEFAULT_ENV})")
    p.add_argument("--agent", default=None, help="agent name (default: the environment's first agent)")
    p.add_argument("--episodes", type=int, default=3, help="number of episodes, at least 1 (default 3)")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the first episode, >= 0; episode i uses seed + i (default 0)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="episode time limit [s], finite and > 0 (default: the env's)",
    )
    p.add_argument(
        "--env-kwargs",
        default="{}",
        metavar="JSON",
        help="JSON object of keyword arguments for gymnasium.make, e.g. '{\"wind\": 0.3}' (not render_mode)",
    )
    p.add_argument(
        "--settle-time",
        type=float,
        default=metrics.SETTLE_TIME,
        help=f"settling time [s], finite, >= 0: errors count from then on (default {metrics.SETTLE_TIME:g})",
    )
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="write a trajectory plot (.png, .pdf, .svg ...); hover tasks also get a close-up, "
        "<name>_zoom.<ext> (default: no plot)",
    )
    p.add_argument(
        "--video",
        default=None,
        metavar="FILE",
        help=f"video of the first episode ({', '.join(VIDEO_SUFFIXES)})",
    )
    p.add_argument("--json", default=None, metavar="FILE", help="write the metrics as JSON to this file")
    p.add_argument(
        "--algo", default=None, help="algorithm of an sb3:PATH.zip agent (ppo, sac, a2c, td3; default ppo)"
    )
    p.add_argument("--list-agents", action="store_true", help="list the agents and what they measure")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="processes the episodes are shared over, at least 1; the report is the same as with 1 "
        "(default 1; not with --video)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def suite_ids() -> list[str]:
    """The registered ``uav_envs/...`` ids, sorted."""
    return sorted(k for k in gymnasium.registry if k.startswith("uav_envs/"))


def check_env_id(env_id: str) -> None:
    """Raise :class:`EvaluationError` listing the registered ids if ``env_id`` is not one."""
    if env_id not in gymnasium.registry:
        raise EvaluationError(f"unknown environment {env_id!r}; registered: {', '.join(suite_ids())}")


def check_options(
    episodes: int,
    seed: int,
    duration: float | None,
    settle_time: float,
    env_kwargs: dict[str, Any] | None,
    jobs: int = 1,
    video: bool = False,
) -> None:
    """Check the numeric options and the keyword arguments before anything is built.

    Raises:
        EvaluationError: Naming the option: ``--episodes`` below 1, a negative ``--seed`` (reset
            seeds are >= 0), a ``--duration`` that is not finite and > 0, a ``--settle-time``
            that is not finite and >= 0, or ``--env-kwargs`` that set ``render_mode`` (the tool
            renders off screen for ``--video`` only), ``--jobs`` below 1, or more than one job
            with a video (``video``: one is asked for).
    """
    if episodes < 1:
        raise EvaluationError(f"--episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise EvaluationError(f"--seed must be >= 0 (episode i is reset with seed + i), got {seed}")
    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise EvaluationError(f"--duration must be a finite number of seconds > 0, got {duration}")
    if not (math.isfinite(settle_time) and settle_time >= 0.0):
        raise EvaluationError(f"--settle-time must be a finite number of seconds >= 0, got {settle_time}")
    if env_kwargs and "render_mode" in env_kwargs:
        raise EvaluationError(
            f"--env-kwargs: render_mode ({env_kwargs['render_mode']!r}) is set by the tool "
            "(off-screen frames for --video); leave it out"
        )
    if jobs < 1:
        raise EvaluationError(f"--jobs must be at least 1, got {jobs}")
    if jobs > 1 and video:
        raise EvaluationError("--jobs: a video is rendered in one process; leave --jobs at 1 with --video")


def parse_env_kwargs(text: str) -> dict[str, Any]:
    """The ``--env-kwargs`` JSON object.

    Raises:
        EvaluationError: Naming the option, for malformed JSON or JSON that is not an object.
    """
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise EvaluationError(f"--env-kwargs is not valid JSON ({exc}): {text!r}") from None
    if not isinstance(value, dict):
        raise EvaluationError(f"--env-kwargs must be a JSON object, got {text!r}")
    return value


def evaluate(
    env_id: str,
    agent_name: str,
    episodes: int = 3,
    seed: int = 0,
    *,
    duration: float | None = None,
    env_kwargs: dict[str, Any] | None = None,
    settle_time: float = metrics.SETTLE_TIME,
    video: bool = False,
    progress: bool = False,
    algo: str = "ppo",
    video_path: str | Path | None = None,
    jobs: int = 1,
) -> tuple[dict[str, Any], list[EpisodeLog], list[np.ndarray], Any, float]:
    """Run the episodes and compute the metrics.

    Args:
        env_id: Registered environment id.
        agent_name: Registered agent.
        episodes: Number of episodes, at least 1.
        seed: Seed of the first episode (>= 0); episode ``i`` is reset with ``seed + i``.
        duration: Episode time limit [s], or ``None`` for the environment's.
        env_kwargs: Keyword arguments of ``gymnasium.make`` (not ``render_mode``); those the
            agent needs are added (:func:`agent_env_kwargs`).
        settle_time: Errors count from this time on [s].
        video: Keep the first episode's frames in memory and return them.
        progress: Show a progress bar on stderr.
        algo: Algorithm of an ``sb3:`` agent.
        video_path: Stream the first episode's frames to this video file as they are rendered
            (:class:`VideoStream`); nothing is kept in memory.
        jobs: Processes to share the episodes over (``>= 1``; more than one only without a
            video). Each process builds the environment and the agent once and flies the
            episodes it is given, each reset with its own seed, so the report equals that of one
            process (an episode does not depend on those flown before it on the same
            environment; tested).

    Returns:
        ``(report, logs, frames, plan, control_hz)`` with ``report`` the JSON document, ``frames``
        the kept frames (empty unless ``video``) and ``control_hz`` the video's frame rate.

    Raises:
        EvaluationError: For an unknown environment or bad options.
        AgentError: For an unknown agent or an airframe mismatch.
    """
    check_env_id(env_id)
    check_options(episodes, seed, duration, settle_time, env_kwargs, jobs, video or video_path is not None)
    kwargs = agent_env_kwargs(agent_name, env_kwargs)
    if video or video_path is not None:
        kwargs["render_mode"] = "rgb_array"
    if duration is not None:
        try:
            hz = float(kwargs.get("control_hz", 50.0))
        except (TypeError, ValueError):
            raise EvaluationError(
                f"--env-kwargs: control_hz must be a number, got {kwargs['control_hz']!r}"
            ) from None
        if not (math.isfinite(hz) and hz > 0.0):
            raise EvaluationError(f"--env-kwargs: control_hz must be finite and > 0, got {hz}")
        kwargs["max_episode_steps"] = max(1, round(duration * hz))
    try:
        env = gymnasium.make(env_id, **kwargs)
    except (TypeError, ValueError) as exc:  # an unknown keyword or a bad value of one
        raise EvaluationError(f"{env_id} rejected the keyword arguments {env_kwargs}: {exc}") from exc
    try:
        kind = task_kind(env)
        agent = make_agent(agent_name, env, algo=algo)  # checked here before any worker starts
        control_hz = float(env.unwrapped.control_hz)  # type: ignore[attr-defined]
        every = max(1, round(control_hz / 25.0))
        frames: list[np.ndarray] = []
        if jobs > 1 and episodes > 1:
            logs, plan = _episodes_in_processes(
                env_id, agent_name, kwargs, algo, seed, episodes, jobs, progress
            )
        else:
            sink: FrameSink | None = frames if video else None
            logs = _episodes_here(
                env,
                agent,
                f"{agent_name} on {env_id}",
                seed,
                episodes,
                every,
                control_hz / every,
                progress,
                sink,
                video_path,
            )
            plan = env.unwrapped.plan  # type: ignore[attr-defined]
    finally:
        env.close()
    per_episode = [log_metrics(kind, log, settle_time) for log in logs]
    report = {
        "env_id": env_id,
        "agent": agent_name,
        "measures": agent.measures,
        "task": kind,
        "settle_time_s": settle_time,
        "env_kwargs": {k: v for k, v in kwargs.items() if k != "render_mode"},
        "episodes": per_episode,
        "summary": metrics.summarize(per_episode),
    }
    return report, logs, frames, plan, control_hz / every


def _episodes_here(
    env: gymnasium.Env[Any, Any],
    agent: Agent,
    label: str,
    seed: int,
    episodes: int,
    every: int,
    frame_rate: float,
    progress: bool,
    frames: FrameSink | None,
    video_path: str | Path | None,
) -> list[EpisodeLog]:
    """The episodes ``seed .. seed + episodes - 1`` flown in turn on ``env``; the first one's
    frames (every ``every`` steps) appended to ``frames`` or streamed to ``video_path`` at
    ``frame_rate`` [1/s], and a progress bar (``label``) counting the steps."""
    logs: list[EpisodeLog] = []
    bar: Any = None
    if progress:
        from tqdm import tqdm

        steps = getattr(env.spec, "max_episode_steps", None) if env.spec is not None else None
        bar = tqdm(
            total=None if steps is None else episodes * int(steps), desc=label, unit="step", file=sys.stderr
        )
    stream = None if video_path is None else VideoStream(video_path, frame_rate)
    sink: FrameSink | None = stream if stream is not None else frames
    try:
        for i in range(episodes):
            if bar is not None:
                bar.set_postfix_str(f"episode {i + 1}/{episodes}")
            logs.append(
                run_episode(
                    env, agent, seed + i, sink if i == 0 else None, every, None if bar is None else bar.update
                )
            )
            if stream is not None and i == 0:
                stream.finish()  # the first episode's video, moved onto the path after the last
                if stream.n_frames == 0:
                    raise EvaluationError("no frames to write: the environment rendered nothing")
        if stream is not None:
            stream.commit()
    finally:
        if bar is not None:
            bar.close()
        if stream is not None:  # after a commit, nothing; else the path keeps what it held
            stream.abort()
    return logs


#: A worker process's environment and agent (:func:`_worker_start`), built once per process.
_WORKER: dict[str, Any] = {}


def _worker_start(env_id: str, agent_name: str, kwargs: dict[str, Any], algo: str) -> None:
    """Build the environment and the agent of one worker process of :func:`_episodes_in_processes`."""
    env = gymnasium.make(env_id, **kwargs)  # the module's import of uav_envs registered the ids
    _WORKER["env"] = env
    _WORKER["agent"] = make_agent(agent_name, env, algo=algo)


def _worker_episode(index: int, seed: int, last: bool) -> tuple[int, EpisodeLog, Any]:
    """Fly one episode in a worker process: its index, its log and, for the last one, the plan."""
    env = _WORKER["env"]
    log = run_episode(env, _WORKER["agent"], seed)
    return index, log, (env.unwrapped.plan if last else None)


def _episodes_in_processes(
    env_id: str,
    agent_name: str,
    kwargs: dict[str, Any],
    algo: str,
    seed: int,
    episodes: int,
    jobs: int,
    progress: bool,
) -> tuple[list[EpisodeLog], Any]:
    """The episodes ``seed .. seed + episodes - 1`` flown by ``jobs`` spawned processes, their logs
    in episode order and the plan of the last one (a progress bar counts the episodes)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    logs: list[EpisodeLog | None] = [None] * episodes
    plan: Any = None
    bar: Any = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=episodes, desc=f"{agent_name} on {env_id}", unit="episode", file=sys.stderr)
    try:
        with ProcessPoolExecutor(
            max_workers=min(jobs, episodes),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_worker_start,
            initargs=(env_id, agent_name, kwargs, algo),
        ) as pool:
            futures = [pool.submit(_worker_episode, i, seed + i, i == episodes - 1) for i in range(episodes)]
            for future in as_completed(futures):
                index, log, last_plan = future.result()
                logs[index] = log
                if last_plan is not None:
                    plan = last_plan
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return [log for log in logs if log is not None], plan


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``uav-evaluate`` (and ``python -m baselines.evaluate``).

    Returns:
        0 on success, 2 on bad input (the message goes to stderr), 130 when interrupted (Ctrl-C)
        before the report.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list_agents:
        print(list_agents())
        return 0
    env_id = args.env or DEFAULT_ENV
    try:
        # Everything is checked, and every output file tried, before the first episode.
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        check_options(
            args.episodes, args.seed, args.duration, args.settle_time, env_kwargs, args.jobs, bool(args.video)
        )
        check_env_id(env_id)
        if args.json:
            check_output_path("--json", args.json)
        if args.plot:
            check_output_path("--plot", args.plot, plot_suffixes())
        if args.video:
            check_output_path("--video", args.video, VIDEO_SUFFIXES)
        if args.algo is not None and not (args.agent or "").startswith("sb3:"):
            raise EvaluationError(f"--algo {args.algo}: only an sb3:PATH.zip agent takes an algorithm")
        if args.agent:
            agent_name = args.agent
        else:
            try:
                agent_name = default_agent(env_id)
            except AgentError:
                raise EvaluationError(no_agent_message(env_id, env_kwargs)) from None
        report, logs, _, plan, _ = evaluate(
            env_id,
            agent_name,
            args.episodes,
            args.seed,
            duration=args.duration,
            env_kwargs=env_kwargs,
            settle_time=args.settle_time,
            progress=not args.no_progress,
            algo=args.algo or "ppo",
            video_path=args.video or None,
            jobs=args.jobs,
        )
    except (EvaluationError, AgentError, OutputPathError) as exc:
        print(f"uav-evaluate: error: {exc}", file=sys.stderr)
        return 2
    except PlanningError as exc:  # the agent found no route on this plan
        print(f"uav-evaluate: error: {agent_name} found no route on this plan: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uav-evaluate: interrupted; no output file was written or replaced", file=sys.stderr)
        return 130
    print(f"{agent_name} ({report['measures']}) on {env_id}, {len(logs)} episode(s)")
    print(format_table(report["episodes"], report["summary"]))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(_jsonable(report), indent=2))
        print(f"metrics written to {out}")
    if args.plot:
        from baselines.plotting import plot_trajectories

        ref = logs[0].reference
        goal = logs[0].goal if report["task"] == "hover" else None
        height = 1.0 if ref is None else float(-ref[0, 2])
        if goal is not None:
            height = float(-goal[2])
        use = logs[0].plan_use
        written = plot_trajectories(
            plan,
            [log.arrays()[1] for log in logs],
            args.plot,
            reference=ref,
            goal=goal,
            title=f"{agent_name} on {env_id}",
            height=height,
            starts=None if use is None else use.starts,
            goals=None if use is None else use.goals,
            waypoints=None if use is None else use.paths,
        )
        print(f"trajectory plot written to {written}")
        if goal is not None:
            from baselines.plotting import plot_hover_zoom

            zoom = plot_hover_zoom(
                [log.arrays()[1] for log in logs],
                goal,
                written.with_name(written.stem + "_zoom" + written.suffix),
                title=f"{agent_name}: around the hover point",
            )
            print(f"close-up written to {zoom}")
    if args.video:
        print(f"video written to {args.video}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
