"""A fixed-size summary of the laser scan for learned policies: sector minima, lines and corners.

A 1081-beam scan is a large, redundant input. :class:`LaserFeatures` replaces (or augments)
``obs["laser"]`` with

- ``"laser_sectors"``: the scan min-pooled over ``n_sectors`` contiguous sectors of beams, shape
  ``(n_sectors,)`` [m] (the nearest return in each sector; ``max_range`` for a sector with no
  return), the clearance a collision-avoiding policy needs;
- optionally ``"laser_lines"`` ``(3 k_lines,)``: the ``k_lines`` longest lines
  ``(alpha [rad], r [m], length [m])`` of :func:`baselines.features.extract_lines`
  (split-and-merge and the maximum-likelihood fit of section 8.3.2, (8.22)-(8.24)), and
  ``"laser_corners"`` ``(4 k_corners,)``: ``(x [m], y [m], opening angle [rad], convex)`` of the
  first ``k_corners`` corners of :func:`baselines.features.extract_corners` ((8.25)-(8.26)),
  nearest first; both flattened row by row (``reshape(k, 3)`` gives the table back; flat vectors
  are what SB3's ``MultiInputPolicy`` expects) and zero-padded, with ``"laser_lines_mask"`` and
  ``"laser_corners_mask"`` (``1`` for a real feature, ``0`` for padding).

Everything is in the scanner's frame (beam angle ``0`` forward, positive towards its ``y`` axis).
The laser samples at its own rate and the environment holds the scan in between
(``info["sample_time"]["laser"]``); the features are recomputed only when the scan changes.

Cost (``bench/wrappers_bench.py``, ``docs/wrappers.md``): the sector minima are a few percent of
an environment step; with the 4 longest lines and 2 corners of a 1081-beam scan (the compiled
extraction of :mod:`baselines.features`) about half a step, within the one-step budget. Lines and
corners are off by default all the same: most policies need only the clearances.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from baselines.agents.envinfo import sensor
from baselines.features import extract_corners, extract_lines, range_sigma
from uav_envs.frames import FloatArray


def sector_bounds(n_beams: int, n_sectors: int) -> np.ndarray:
    """First beam index of each of ``n_sectors`` contiguous sectors of a scan, shape ``(n_sectors,)``.

    Sector ``i`` holds beams ``[floor(i n / m), floor((i + 1) n / m))``: sizes differ by at most one.

    Raises:
        ValueError: Unless ``1 <= n_sectors <= n_beams``.
    """
    if not (1 <= n_sectors <= n_beams):
        raise ValueError(f"n_sectors must be in [1, n_beams={n_beams}], got {n_sectors}")
    return (np.arange(n_sectors) * n_beams) // n_sectors


def sector_minima(ranges: ArrayLike, starts: np.ndarray, max_range: float) -> FloatArray:
    """Nearest return in each sector [m], shape ``(len(starts),)``; ``max_range`` where none.

    Args:
        ranges: Ranges [m], shape ``(n,)``, ``0`` for no return.
        starts: First beam of each sector (:func:`sector_bounds`).
        max_range: Value of a sector without a return [m].
    """
    r = np.asarray(ranges, dtype=np.float64)
    r = np.where(r > 0.0, r, np.inf)
    m = np.minimum.reduceat(r, starts)
    return np.asarray(np.minimum(m, max_range), dtype=np.float64)


class LaserFeatures(
    gymnasium.ObservationWrapper[dict[str, Any], Any, dict[str, Any]], gymnasium.utils.RecordConstructorArgs
):
    """Observation: the laser scan summarised as sector minima and, optionally, lines and corners.

    Args:
        env: An environment with a ``"laser"`` observation (a ``Dict`` observation space).
        n_sectors: Number of sectors of the min-pooled range vector.
        k_lines: Number of longest lines to report (``0``: none).
        k_corners: Number of nearest corners to report (``0``: none; needs ``k_lines > 0``, as the
            corners come from the extracted lines).
        keep_laser: Keep the full scan ``obs["laser"]`` beside the summary.

    Raises:
        ValueError: For ``n_sectors`` outside ``[1, n_beams]``, ``k_lines`` or ``k_corners``
            negative or above half the beams, corners without lines, a ``keep_laser`` that is not
            a bool, or an environment without a laser.

    >>> import gymnasium, uav_envs
    >>> env = LaserFeatures(gymnasium.make("uav_envs/QuadHover-v0"), n_sectors=36, k_lines=4)
    >>> obs, info = env.reset(seed=0)
    >>> obs["laser_sectors"].shape, obs["laser_lines"].shape, "laser" in obs
    ((36,), (12,), False)
    """

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        n_sectors: int = 36,
        k_lines: int = 0,
        k_corners: int = 0,
        keep_laser: bool = False,
    ) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(
            self, n_sectors=n_sectors, k_lines=k_lines, k_corners=k_corners, keep_laser=keep_laser
        )
        gymnasium.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not (isinstance(space, spaces.Dict) and "laser" in space.spaces):
            raise ValueError(
                f"LaserFeatures needs a Dict observation with a 'laser' entry, got {space} "
                "(make the environment with a laser, e.g. laser='UTM-30LX')"
            )
        laser = sensor(env, "laser")
        self.angles: FloatArray = np.asarray(laser.angles, dtype=np.float64)
        self.max_range = float(laser.max_range)
        n_beams = len(self.angles)
        if isinstance(n_sectors, bool) or not isinstance(n_sectors, int | np.integer):
            raise ValueError(f"n_sectors must be an integer, got {n_sectors!r}")
        for name, k in (("k_lines", k_lines), ("k_corners", k_corners)):
            if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 0:
                raise ValueError(f"{name} must be a non-negative integer, got {k!r}")
            if k > n_beams // 2:  # a line or a corner takes at least two beams
                raise ValueError(
                    f"{name}={k} is more than a scan of {n_beams} beams can hold (at most {n_beams // 2})"
                )
        if not isinstance(keep_laser, bool | np.bool_):
            raise ValueError(f"keep_laser must be True or False, got {keep_laser!r}")
        if k_corners > 0 and k_lines == 0:
            raise ValueError(f"k_corners={k_corners} needs k_lines > 0 (corners come from the lines)")
        self.starts = sector_bounds(n_beams, int(n_sectors))
        self.n_sectors = int(n_sectors)
        self.k_lines = int(k_lines)
        self.k_corners = int(k_corners)
        self.keep_laser = bool(keep_laser)
        self.accuracy = float(getattr(getattr(laser, "spec", None), "range_accuracy", 0.01))
        entries = {k: v for k, v in space.spaces.items() if k != "laser" or self.keep_laser}
        entries["laser_sectors"] = spaces.Box(0.0, self.max_range, (self.n_sectors,), np.float32)
        big = np.float32(max(self.max_range, math.pi))
        if self.k_lines:
            low = np.tile(np.array([-math.pi, 0.0, 0.0], np.float32), (self.k_lines, 1))
            top = np.array([math.pi, self.max_range, 2.0 * self.max_range], np.float32)
            high = np.tile(top, (self.k_lines, 1))
            entries["laser_lines"] = spaces.Box(low.ravel(), high.ravel(), dtype=np.float32)
            entries["laser_lines_mask"] = spaces.MultiBinary(self.k_lines)
        if self.k_corners:
            low = np.tile(np.array([-big, -big, 0.0, 0.0], np.float32), (self.k_corners, 1))
            high = np.tile(np.array([big, big, math.pi, 1.0], np.float32), (self.k_corners, 1))
            entries["laser_corners"] = spaces.Box(low.ravel(), high.ravel(), dtype=np.float32)
            entries["laser_corners_mask"] = spaces.MultiBinary(self.k_corners)
        self.observation_space = spaces.Dict(entries)
        self._last_scan: np.ndarray | None = None
        self._last_features: dict[str, np.ndarray] = {}

    def features(self, ranges: ArrayLike) -> dict[str, np.ndarray]:
        """The summary entries of one scan (``ranges`` [m], shape ``(n_beams,)``, ``0`` = no return)."""
        r = np.asarray(ranges, dtype=np.float64)
        out: dict[str, np.ndarray] = {
            "laser_sectors": sector_minima(r, self.starts, self.max_range).astype(np.float32)
        }
        if not self.k_lines:
            return out
        sigma = range_sigma(np.where(r > 0.0, r, 1.0), self.accuracy)
        lines = extract_lines(r, self.angles, sigma)
        order = sorted(range(len(lines)), key=lambda i: -lines[i].length)
        table = np.zeros((self.k_lines, 3), np.float32)
        mask = np.zeros(self.k_lines, np.int8)
        for row, i in enumerate(order[: self.k_lines]):
            ln = lines[i]
            table[row] = (ln.alpha, min(ln.r, self.max_range), min(ln.length, 2.0 * self.max_range))
            mask[row] = 1
        out["laser_lines"], out["laser_lines_mask"] = table.ravel(), mask
        if self.k_corners:
            corners = sorted(extract_corners(lines), key=lambda c: float(np.hypot(*c.position)))
            ctab = np.zeros((self.k_corners, 4), np.float32)
            cmask = np.zeros(self.k_corners, np.int8)
            lim = float(self.observation_space["laser_corners"].high[0])  # type: ignore[index]
            for row, c in enumerate(corners[: self.k_corners]):
                ctab[row] = (*np.clip(c.position, -lim, lim), c.angle, float(c.convex))
                cmask[row] = 1
            out["laser_corners"], out["laser_corners_mask"] = ctab.ravel(), cmask
        return out

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        """The observation with the laser entry summarised (and dropped unless ``keep_laser``)."""
        obs = {k: v for k, v in observation.items() if k != "laser" or self.keep_laser}
        scan = np.asarray(observation["laser"])
        if self._last_scan is None or not np.array_equal(scan, self._last_scan):
            self._last_features = self.features(scan)
            self._last_scan = scan.copy()
        obs.update({k: v.copy() for k, v in self._last_features.items()})
        return obs
