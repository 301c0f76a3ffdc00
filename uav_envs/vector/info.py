"""``info`` of N vehicles as arrays, laid out as Gymnasium's vector API lays it out.

Gymnasium's :meth:`gymnasium.vector.VectorEnv._add_info` merges the per-environment ``info``
dicts one entry at a time (a Python call per entry, vehicle and step). The environments of this
suite return the same keys every step, so :class:`InfoBatcher` learns the layout once and then
builds each leaf with one ``numpy`` call over the N vehicles. The result is the layout
``_add_info`` gives: every leaf ``key`` is an array with the vehicles along axis 0 beside a
boolean mask ``_key``; a nested dict (``state``, ``sample_time``) is a nested dict of the same.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

#: A leaf of the layout: (key, dtype, shape of one vehicle's value) or (key, nested layout).
_Layout = list[tuple[str, Any, tuple[int, ...] | None]]


def _dtype_of(value: Any) -> tuple[Any, tuple[int, ...]]:
    """The array dtype and per-vehicle shape ``_add_info`` gives a value."""
    if type(value) in (int, float, bool) or isinstance(value, np.number):
        return type(value), ()
    if isinstance(value, np.ndarray):
        return value.dtype, value.shape
    return object, ()


def _layout(info: dict[str, Any]) -> _Layout:
    out: _Layout = []
    for key, value in info.items():
        if isinstance(value, dict):
            out.append((key, _layout(value), None))
        else:
            dtype, shape = _dtype_of(value)
            out.append((key, dtype, shape))
    return out


class _LayoutChanged(Exception):
    """An ``info`` dict of another layout than the first."""


class InfoBatcher:
    """Builds the vector ``info`` of N vehicles whose ``info`` dicts share one layout.

    Args:
        num_envs: Number of vehicles N.
    """

    def __init__(self, num_envs: int) -> None:
        self.num_envs = num_envs
        self._layout: _Layout | None = None
        self._mask = np.ones(num_envs, dtype=np.bool_)

    def batch(self, infos: Sequence[dict[str, Any]]) -> dict[str, Any]:
        """The vector ``info`` of the N dicts ``infos`` (one per vehicle, in order).

        Dicts of another layout than the first (a wrapper adding keys, say) fall back on
        Gymnasium's one-entry-at-a-time merge, so the result is the same either way.

        Returns:
            ``{key: array (N, ...), "_key": bool (N,)}``, nested for nested dicts.
        """
        if len(infos) != self.num_envs:
            raise ValueError(f"InfoBatcher: expected {self.num_envs} info dicts, got {len(infos)}")
        if self._layout is None:
            self._layout = _layout(infos[0])
        layout = self._layout
        try:
            return self._build(layout, infos)
        except _LayoutChanged:
            return merge_infos(infos, self.num_envs, range(self.num_envs))

    def batch_columns(
        self, columns: dict[str, Any], infos: Callable[[], Sequence[dict[str, Any]]]
    ) -> dict[str, Any]:
        """The vector ``info`` from each entry's values over the N vehicles, the same as
        :meth:`batch` of the vehicles' dicts.

        Args:
            columns: ``{key: list of N values}``, a nested dict of the same for a nested dict
                (the values of the types the dicts hold).
            infos: Builds the N dicts, for a layout that is not known yet or has changed.

        Returns:
            What :meth:`batch` returns for the dicts.
        """
        layout = self._layout
        if layout is None:
            return self.batch(infos())
        try:
            return self._build_columns(layout, columns)
        except _LayoutChanged:
            return self.batch(infos())

    def _build_columns(self, layout: _Layout, columns: dict[str, Any]) -> dict[str, Any]:
        if len(columns) != len(layout):
            raise _LayoutChanged
        out: dict[str, Any] = {}
        for key, kind, shape in layout:
            try:
                values = columns[key]
            except KeyError:
                raise _LayoutChanged from None
            if shape is None:
                if not isinstance(values, dict):
                    raise _LayoutChanged
                out[key] = self._build_columns(kind, values)
            else:
                if isinstance(values, dict) or len(values) != self.num_envs:
                    raise _LayoutChanged
                out[key] = self._leaf(kind, shape, values)
            out[f"_{key}"] = self._mask.copy()
        return out

    def _leaf(self, kind: Any, shape: tuple[int, ...], values: list[Any]) -> Any:
        """One leaf's array from its N values (:meth:`_build`'s rule)."""
        if kind is object:
            array = np.empty(self.num_envs, dtype=object)
            array[:] = values
            return array
        try:
            array = np.array(values, dtype=kind)
        except (TypeError, ValueError):
            raise _LayoutChanged from None
        if array.shape[1:] != shape:
            raise _LayoutChanged
        return array

    def _build(self, layout: _Layout, infos: Sequence[dict[str, Any]]) -> dict[str, Any]:
        # The layout is checked by the number of keys per dict and the keys' presence (a
        # KeyError), not value by value: the environments' info keeps its types.
        size = len(layout)
        for info in infos:
            if len(info) != size:
                raise _LayoutChanged
        out: dict[str, Any] = {}
        for key, kind, shape in layout:
            try:
                values = [info[key] for info in infos]
            except KeyError:
                raise _LayoutChanged from None
            if shape is None:
                if not all(isinstance(v, dict) for v in values):
                    raise _LayoutChanged
                out[key] = self._build(kind, values)
            else:
                out[key] = self._leaf(kind, shape, values)
            out[f"_{key}"] = self._mask.copy()
        return out


def merge_infos(infos: Sequence[dict[str, Any]], num_envs: int, indices: Any) -> dict[str, Any]:
    """Gymnasium's merge of ``info`` dicts of some vehicles (``_add_info``'s rules).

    Args:
        infos: One dict per vehicle in ``indices``.
        num_envs: Number of vehicles N.
        indices: The vehicles the dicts belong to.

    Returns:
        The vector ``info``; vehicles not in ``indices`` have a ``False`` mask.
    """
    out: dict[str, Any] = {}
    for info, i in zip(infos, indices, strict=True):
        _add(out, info, int(i), num_envs)
    return out


def _add(out: dict[str, Any], info: dict[str, Any], i: int, n: int) -> dict[str, Any]:
    for key, value in info.items():
        if key == "final_obs":
            array = out.get(key)
            if array is None:
                array = np.full(n, fill_value=None, dtype=object)
            array[i] = value
        elif isinstance(value, dict):
            array = _add(out.get(key, {}), value, i, n)
        else:
            array = out.get(key)
            if array is None:
                dtype, shape = _dtype_of(value)
                array = (
                    np.full(n, None, dtype=object) if dtype is object else np.zeros((n, *shape), dtype=dtype)
                )
            array[i] = value
        mask = out.get(f"_{key}")
        if mask is None:
            mask = np.zeros(n, dtype=np.bool_)
        mask[i] = True
        out[key], out[f"_{key}"] = array, mask
    return out
