"""bench.vector_bench.phases: each phase names a function the vector step calls, and its
wrappers see every phase and are taken off again."""

from __future__ import annotations

import importlib

import uav_envs.vector.lockstep as lockstep
from bench.vector_bench import PHASES, phases
from uav_envs.vector.schedule import TrackRequests


def _target(module_name: str, attr: str) -> object:
    module = importlib.import_module(module_name)
    if attr.startswith("_BATCHED["):
        kind = attr[len("_BATCHED[") : -1]
        return {k.__name__: f for k, f in module._BATCHED.items()}[kind]
    holder: object = module
    for part in attr.split("."):
        holder = getattr(holder, part)
    return holder


def test_phases_see_every_phase_and_restore_the_functions() -> None:
    before = {(m, a): _target(m, a) for _, _, m, a in PHASES}
    assert all(callable(f) for f in before.values())
    # Three vehicles: the batched paths (the barometers' from three on) are the ones timed.
    out = phases(n=3, vehicle_steps=60)
    for label, *_ in PHASES:
        assert out[label] > 0.0, (label, out)
    top = sum(out[label] for label, depth, *_ in PHASES if depth == 0)
    assert 0.0 < top <= out["step"] * 1.05
    assert {(m, a): _target(m, a) for _, _, m, a in PHASES} == before
    assert lockstep.advance_together is before[("uav_envs.vector.lockstep", "advance_together")]
    assert TrackRequests.build is before[("uav_envs.vector.schedule", "TrackRequests.build")]
