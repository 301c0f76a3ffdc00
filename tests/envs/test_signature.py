"""Every environment class shows its whole keyword list in its signature (``help``, editors)."""

from __future__ import annotations

import inspect

import gymnasium
import pytest

import uav_envs


@pytest.mark.parametrize("env_id", sorted(uav_envs.ENVIRONMENTS))
def test_signature_lists_every_keyword_with_its_default(env_id: str) -> None:
    cls = gymnasium.registry[env_id].entry_point
    assert isinstance(cls, str)
    module, name = cls.split(":")
    env_cls = getattr(__import__(module, fromlist=[name]), name)
    params = inspect.signature(env_cls).parameters
    assert dict((k, p.default) for k, p in params.items()) == env_cls.keyword_defaults()
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params.values())
    # The reward weights of the task and the shared keywords are both there.
    assert {"airframe", "floor_plan", "noise", "control_hz", "crash_penalty"} <= set(params)
    with pytest.raises(TypeError, match="unexpected keyword"):
        gymnasium.make(env_id, not_a_keyword=1)
