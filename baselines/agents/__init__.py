"""Classical agents: the thesis's controllers and planners flying the environments.

Every agent has ``reset(seed=None)`` and ``act(obs, info) -> sticks`` (:class:`Agent`) and declares
whether it measures only the thesis's sensors or reads the ground truth (``measures``). Sensor-only
agents get ``info`` through :class:`SensorInfoView`, which refuses ``info["state"]``.

>>> from baselines.agents import AGENTS
>>> AGENTS["coaxial-hover-sensors"].measures
'sensors'
"""

from baselines.agents.base import (
    Agent,
    AgentError,
    OracleAccessError,
    SensorInfoView,
    info_view,
    run_agent_step,
)
from baselines.agents.registry import AGENTS, AgentSpec, agent_spec, default_agent, make_agent
from baselines.agents.visual_hover import VisualHoverAgent, VisualHoverConfig

__all__ = [
    "AGENTS",
    "Agent",
    "AgentError",
    "AgentSpec",
    "OracleAccessError",
    "SensorInfoView",
    "VisualHoverAgent",
    "VisualHoverConfig",
    "agent_spec",
    "default_agent",
    "info_view",
    "make_agent",
    "run_agent_step",
]
