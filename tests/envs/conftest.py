"""Shared fixtures of the environment tests: every registered id, and a made environment."""

from __future__ import annotations

from collections.abc import Iterator

import gymnasium
import pytest

import uav_envs

#: Every id registered by ``import uav_envs``.
ENV_IDS: list[str] = sorted(uav_envs.ENVIRONMENTS)


@pytest.fixture(params=ENV_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def env(env_id: str) -> Iterator[gymnasium.Env]:
    e = gymnasium.make(env_id)
    yield e
    e.close()
