"""The interface every classical agent shares, and the info view that keeps sensor-only agents honest.

An agent is a stateful policy over the raw environment: :meth:`Agent.reset` starts an episode and
:meth:`Agent.act` maps one observation (and the step's ``info``) to the four normalised sticks
``(delta_ail, delta_ele, delta_thr, delta_rud)`` in ``[-1, 1]`` (docs/environments.md); an agent
that drops a payload also answers :meth:`Agent.release_requested` after each ``act``.

Each agent declares what it measures (:data:`Measures`):

- ``"sensors"``: only the sensor entries of the observation (laser, IMU, barometer, camera,
  height laser; not ``goal``, which is computed from the true position) and the timing keys of
  ``info``, as the thesis flew them. Such an agent must never read the ground truth
  ``info["state"]``; :func:`info_view` hands it a :class:`SensorInfoView` in which that key does
  not exist and raises :class:`OracleAccessError` on access.
- ``"oracle"``: the ground truth ``info["state"]`` is available, which separates control quality
  from estimation quality.

:func:`run_agent_step` is the one place where an agent meets ``info``; the evaluation tool and the
tests go through it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar, Literal

import numpy as np

from uav_envs.frames import FloatArray
from uav_envs.sensors.registry import SENSORS

#: What an agent measures: the thesis's sensors only, or the ground truth state.
Measures = Literal["sensors", "oracle"]
#: The airframes of the suite.
AirframeName = Literal["coaxial", "quadrotor"]

#: The key of the ground-truth state in ``info`` (docs/environments.md).
STATE_KEY = "state"
#: The keys of ``info`` a sensor-only agent may read: the time and the sensors' sample times.
#: Everything else (reward terms, the wind, ``is_success``, ``crash_reason``) derives from the truth.
SENSOR_INFO_KEYS = frozenset({"t", "sample_time"})
#: The observation entries a sensor-only agent may read: the sensors of the sensor registry.
#: (``goal`` is computed from the true position, so it is not a measurement.)
SENSOR_OBS_KEYS = frozenset(SENSORS)


class AgentError(ValueError):
    """An agent was built or used with invalid input; the message names what was wrong."""


class OracleAccessError(KeyError):
    """A sensor-only agent tried to read the ground-truth ``info["state"]``."""

    def __str__(self) -> str:  # KeyError would print the repr of its argument
        return str(self.args[0]) if self.args else "oracle access"


class SensorInfoView(Mapping[str, Any]):
    """A read-only view of a step's ``info`` without the ground truth.

    Only the keys of :data:`SENSOR_INFO_KEYS` (the time and the sample times) read through to
    the wrapped dictionary. Every other key, ``"state"`` above all, is not in the view (``in`` is
    ``False``, iteration skips it), and reading it raises :class:`OracleAccessError` naming the
    agent, so that a sensor-only agent that reaches for the truth fails loudly instead of silently
    cheating.

    Example:
        >>> view = SensorInfoView({"t": 0.5, "state": {}}, agent="demo")
        >>> view["t"], "state" in view, sorted(view)
        (0.5, False, ['t'])

    Args:
        info: The environment's ``info`` dictionary (not copied).
        agent: Name of the agent, for the error message.
    """

    def __init__(self, info: Mapping[str, Any], agent: str = "agent") -> None:
        self._info = info
        self._agent = agent

    def _refuse(self, key: str = STATE_KEY) -> OracleAccessError:
        return OracleAccessError(
            f"agent {self._agent!r} measures 'sensors' only and may not read info[{key!r}] "
            f"(derived from the ground truth; it may read {sorted(SENSOR_INFO_KEYS)}); declare it "
            "'oracle' or estimate the state from the observation"
        )

    def __getitem__(self, key: str) -> Any:
        if key not in SENSOR_INFO_KEYS:
            raise self._refuse(key)
        return self._info[key]

    def get(self, key: str, default: Any = None) -> Any:
        """``info.get`` for the sensor keys; any other key raises :class:`OracleAccessError`."""
        if key not in SENSOR_INFO_KEYS:
            raise self._refuse(key)
        return self._info.get(key, default)

    def __contains__(self, key: object) -> bool:
        return key in SENSOR_INFO_KEYS and key in self._info

    def __iter__(self) -> Iterator[str]:
        return (k for k in self._info if k in SENSOR_INFO_KEYS)

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return f"SensorInfoView({sorted(self)!r})"


class Agent(ABC):
    """A classical agent: ``reset(seed=None)`` then ``act(obs, info) -> sticks`` each step.

    Subclasses set the class attributes :attr:`measures` and :attr:`airframe` and implement
    :meth:`reset` and :meth:`act`.
    """

    #: What the agent reads: ``"sensors"`` or ``"oracle"``.
    measures: ClassVar[Measures]
    #: The airframe the agent flies.
    airframe: AirframeName
    #: Registry name, set by :func:`baselines.agents.make_agent` (class name otherwise).
    name: str = ""

    @abstractmethod
    def reset(self, seed: int | None = None) -> None:
        """Start an episode: forget filters and integrators.

        Args:
            seed: Seed for any randomness of the agent (the classical agents have none).
        """

    @abstractmethod
    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks for one control step.

        Args:
            obs: The environment's observation dictionary.
            info: The step's ``info`` (a :class:`SensorInfoView` for sensor-only agents).

        Returns:
            ``(delta_ail, delta_ele, delta_thr, delta_rud)`` in ``[-1, 1]``, shape ``(4,)``.
        """

    def release_requested(self) -> bool:
        """Whether the last :meth:`act` asks for the payload to be released before the step.

        The sticks stay the environment's four; an agent that carries a payload (the SAFMC
        mission, section 9.4) says here, from what it measures, when to let it go, and the
        evaluation loop calls the environment's ``release_payload()``
        (:func:`baselines.evaluate.forward_release`). ``False`` unless overridden.
        """
        return False


def info_view(agent: Agent, info: Mapping[str, Any]) -> Mapping[str, Any]:
    """What ``agent`` may see of ``info``: all of it for oracle agents, a :class:`SensorInfoView` otherwise.

    Raises:
        AgentError: If the agent declares neither ``"sensors"`` nor ``"oracle"``.
    """
    measures = getattr(agent, "measures", None)
    if measures == "oracle":
        return info
    if measures == "sensors":
        return SensorInfoView(info, agent.name or type(agent).__name__)
    raise AgentError(
        f"agent {type(agent).__name__} must declare measures 'sensors' or 'oracle', got {measures!r}"
    )


def run_agent_step(agent: Agent, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
    """Ask ``agent`` for its sticks, giving it only what it declares to measure.

    Returns:
        The sticks as float32, clipped to ``[-1, 1]``, shape ``(4,)``.

    Raises:
        OracleAccessError: If a sensor-only agent reads ``info["state"]``.
        AgentError: If the agent returns something other than four finite numbers.
    """
    if getattr(agent, "measures", None) == "sensors":
        obs = {k: v for k, v in obs.items() if k in SENSOR_OBS_KEYS}
    action = np.asarray(agent.act(obs, info_view(agent, info)), dtype=np.float64)
    if action.shape != (4,) or not np.all(np.isfinite(action)):
        raise AgentError(
            f"agent {agent.name or type(agent).__name__} must return 4 finite sticks, got {action!r}"
        )
    return np.clip(action, -1.0, 1.0).astype(np.float32)
