"""The vector ``info`` builder against Gymnasium's own merge (``VectorEnv._add_info``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from gymnasium.vector import VectorEnv

from tests.vector.bits import assert_bit_equal
from uav_envs.vector.info import InfoBatcher, merge_infos


def gymnasium_merge(infos: list[dict[str, Any]], n: int, indices: list[int]) -> dict[str, Any]:
    vec = VectorEnv()
    vec.num_envs = n
    out: dict[str, Any] = {}
    for info, i in zip(infos, indices, strict=True):
        out = vec._add_info(out, info, i)
    return out


def _infos(n: int) -> list[dict[str, Any]]:
    return [
        {
            "t": 0.02 * i,
            "state": {"position": np.arange(3.0) + i, "flag": bool(i % 2)},
            "crash_reason": "wall" * i,
            "count": i,
            "f32": np.float32(i),
        }
        for i in range(n)
    ]


def test_batch_equals_gymnasium_merge() -> None:
    infos = _infos(4)
    batcher = InfoBatcher(4)
    assert_bit_equal(batcher.batch(infos), gymnasium_merge(infos, 4, [0, 1, 2, 3]))
    again = _infos(4)  # the learnt layout, second call
    assert_bit_equal(batcher.batch(again), gymnasium_merge(again, 4, [0, 1, 2, 3]))


def test_changed_layouts_fall_back_to_the_same_result() -> None:
    batcher = InfoBatcher(3)
    batcher.batch(_infos(3))
    extra = _infos(3)
    extra[1]["episode"] = {"r": 1.0}
    missing = _infos(3)
    del missing[0]["count"]
    missing[0]["other"] = 1
    for infos in (extra, missing):
        assert_bit_equal(batcher.batch(infos), gymnasium_merge(infos, 3, [0, 1, 2]))
    shape = _infos(3)
    shape[2]["state"] = {"position": np.zeros(4), "flag": True}
    with pytest.raises(ValueError):  # as Gymnasium's merge: one shape per entry
        batcher.batch(shape)
    with pytest.raises(ValueError):
        gymnasium_merge(shape, 3, [0, 1, 2])


def test_merge_of_some_vehicles_equals_gymnasium_merge() -> None:
    infos = _infos(2)
    assert_bit_equal(merge_infos(infos, 5, [1, 3]), gymnasium_merge(infos, 5, [1, 3]))
    finals = [{"final_obs": {"x": np.ones(2)}, "final_info": infos[0]}]
    assert_bit_equal(merge_infos(finals, 3, [2]), gymnasium_merge(finals, 3, [2]))


def _columns(infos: list[dict[str, Any]]) -> dict[str, Any]:
    """The dicts' entries as columns (values over the vehicles), nested as the dicts are."""
    out: dict[str, Any] = {}
    for key, value in infos[0].items():
        values = [info[key] for info in infos]
        out[key] = _columns(values) if isinstance(value, dict) else values
    return out


def test_batch_columns_equals_gymnasium_merge_and_falls_back() -> None:
    batcher = InfoBatcher(3)
    infos = _infos(3)
    # Before a layout is known the dicts are built and merged.
    assert_bit_equal(
        batcher.batch_columns(_columns(infos), lambda: infos), gymnasium_merge(infos, 3, [0, 1, 2])
    )
    again = _infos(3)
    assert_bit_equal(
        batcher.batch_columns(_columns(again), lambda: pytest.fail("the layout is known")),
        gymnasium_merge(again, 3, [0, 1, 2]),
    )
    extra = _infos(3)
    for info in extra:
        info["episode"] = {"r": 1.0}
    assert_bit_equal(
        batcher.batch_columns(_columns(extra), lambda: extra), gymnasium_merge(extra, 3, [0, 1, 2])
    )
