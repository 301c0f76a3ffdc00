"""Indoor wind: Gauss-Markov turbulence plus discrete (1 - cos) gusts, stronger near walls.

The air velocity seen by a vehicle is the sum of

* turbulence: on each NED axis a first-order Gauss-Markov process (the Dryden form of first
  order) with standard deviation ``sigma`` and correlation time ``tau``. Between two queries the
  process is advanced exactly,
  ``x_k = rho x_(k-1) + sigma sqrt(1 - rho^2) n_k``, ``n_k ~ N(0, 1)``,
  ``rho = exp(-dt / tau - |dp| / L)``: the correlation decays with the elapsed time and with the
  distance ``|dp|`` the vehicle has moved through the (frozen) eddies of size ``L``;
* discrete gusts: horizontal gusts arrive as a Poisson process; each has the profile
  ``v(t) = v_peak (1 - cos(2 pi (t - t_0) / T)) / 2`` for ``t_0 <= t <= t_0 + T`` (zero outside),
  a random horizontal direction, peak speed and duration. Near a wall the gusts are amplified by
  ``1 + wall_gain exp(-d / wall_length)``, ``d`` the distance to the nearest wall: the thesis
  attributes the largest excursion of its corner-hover test to a gust reflected from the wall
  (section 4.7).

Everything scales with ``intensity`` [m/s], by default the standard deviation of the horizontal
turbulence; ``intensity = 0`` gives exactly zero and draws nothing (gusts scheduled by hand with
:meth:`GustModel.add_gust` still blow). All randomness comes from the generator
given to the constructor or to :meth:`GustModel.reset`, with explicit ``size=`` on every draw.
The air velocity is uniform over the vehicle (a point model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray


def one_minus_cosine(t: float, start: float, duration: float) -> float:
    """Shape of a discrete gust, ``(1 - cos(2 pi (t - start) / duration)) / 2`` inside it, else 0.

    Args:
        t: Time [s].
        start: Gust onset ``t_0`` [s].
        duration: Gust length ``T`` [s], positive.

    Returns:
        The fraction of the peak speed, in ``[0, 1]``.
    """
    tau = t - start
    if tau <= 0.0 or tau >= duration:
        return 0.0
    return 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / duration))


@dataclass(frozen=True)
class Gust:
    """One discrete (1 - cos) gust.

    Attributes:
        start: Onset time [s].
        duration: Length [s].
        peak: Peak air velocity far from walls, NED [m/s].
    """

    start: float
    duration: float
    peak: tuple[float, float, float]

    @property
    def end(self) -> float:
        """End time [s]."""
        return self.start + self.duration

    def velocity(self, t: float) -> tuple[float, float, float]:
        """The gust's air velocity at ``t`` far from walls, NED [m/s]."""
        f = one_minus_cosine(t, self.start, self.duration)
        return (f * self.peak[0], f * self.peak[1], f * self.peak[2])


def _check_range(name: str, pair: tuple[float, float]) -> tuple[float, float]:
    lo, hi = float(pair[0]), float(pair[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        raise ValueError(f"GustModel: {name} must satisfy 0 < low <= high, got {pair}")
    return lo, hi


def _check_nonnegative(name: str, value: float) -> float:
    v = float(value)
    if not (v >= 0.0) or math.isnan(v):
        raise ValueError(f"GustModel: {name} must be a non-negative number, got {value!r}")
    return v


class GustModel:
    """Seeded wind: Gauss-Markov turbulence and (1 - cos) gusts (see the module docstring).

    Queries must come in non-decreasing time; the first query after :meth:`reset` starts the
    turbulence from its stationary distribution.

    Args:
        intensity: Reference wind speed [m/s]: the horizontal turbulence standard deviation (times
            ``horizontal_ratio``) and the unit of the gust peaks; 0 disables the random wind.
        rng: The generator every draw comes from.
        correlation_time: ``tau`` of the turbulence [s].
        correlation_length: ``L``, size of the frozen eddies [m] (``math.inf``: time only).
        horizontal_ratio: Horizontal turbulence standard deviation per unit ``intensity`` [1]
            (0: gusts only).
        vertical_ratio: Vertical turbulence standard deviation per unit ``intensity`` [1].
        gust_rate: Mean number of gusts per second [1/s] (0: none).
        gust_peak: Range of the peak gust speed per unit ``intensity`` [1], drawn uniformly.
        gust_duration: Range of the gust length [s], drawn uniformly.
        wall_gain: Extra gust amplification at a wall [1] (0: none).
        wall_length: Decay length of the wall amplification [m].
    """

    def __init__(
        self,
        intensity: float,
        rng: np.random.Generator,
        *,
        correlation_time: float = 2.0,
        correlation_length: float = 3.0,
        horizontal_ratio: float = 1.0,
        vertical_ratio: float = 0.5,
        gust_rate: float = 0.1,
        gust_peak: tuple[float, float] = (1.0, 3.0),
        gust_duration: tuple[float, float] = (0.5, 2.0),
        wall_gain: float = 1.5,
        wall_length: float = 0.5,
    ) -> None:
        self.intensity = _check_nonnegative("intensity", intensity)
        tau = float(correlation_time)
        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(
                f"GustModel: correlation_time must be positive and finite, got {correlation_time!r}"
            )
        length = float(correlation_length)
        if not (length > 0.0):
            raise ValueError(f"GustModel: correlation_length must be positive, got {correlation_length!r}")
        wall_len = float(wall_length)
        if not (math.isfinite(wall_len) and wall_len > 0.0):
            raise ValueError(f"GustModel: wall_length must be positive and finite, got {wall_length!r}")
        self.correlation_time = tau
        self.correlation_length = length
        self.horizontal_ratio = _check_nonnegative("horizontal_ratio", horizontal_ratio)
        self.vertical_ratio = _check_nonnegative("vertical_ratio", vertical_ratio)
        self.gust_rate = _check_nonnegative("gust_rate", gust_rate)
        self.gust_peak = _check_range("gust_peak", gust_peak)
        self.gust_duration = _check_range("gust_duration", gust_duration)
        self.wall_gain = _check_nonnegative("wall_gain", wall_gain)
        self.wall_length = wall_len
        self.reset(rng)

    @property
    def sigma(self) -> FloatArray:
        """Turbulence standard deviation per NED axis [m/s], shape ``(3,)``."""
        s = self.intensity
        return np.array([self.horizontal_ratio * s, self.horizontal_ratio * s, self.vertical_ratio * s])

    @property
    def gusts(self) -> tuple[Gust, ...]:
        """The gusts drawn or added so far that have not ended before the last query."""
        return tuple(self._gusts)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the turbulence and the gusts; optionally take a new generator.

        Args:
            rng: The new generator; ``None`` keeps the current one.
        """
        if rng is not None:
            self.rng = rng
        self._t: float | None = None
        self._pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._turb = [0.0, 0.0, 0.0]
        self._gusts: list[Gust] = []
        self._next_gust = self._draw_interval(0.0)

    def add_gust(self, start: float, duration: float, peak: ArrayLike) -> Gust:
        """Schedule a gust by hand (for scripted scenarios), in addition to the random ones.

        Args:
            start: Onset [s].
            duration: Length [s], positive.
            peak: Peak air velocity far from walls, NED [m/s], shape ``(3,)``.

        Returns:
            The gust.
        """
        pk = np.asarray(peak, dtype=np.float64)
        if pk.shape != (3,) or not np.all(np.isfinite(pk)):
            raise ValueError(f"GustModel.add_gust: peak must be 3 finite numbers, got {peak!r}")
        if not (math.isfinite(duration) and duration > 0.0 and math.isfinite(start)):
            raise ValueError(
                f"GustModel.add_gust: need a finite start and a positive duration, got {start}, {duration}"
            )
        gust = Gust(float(start), float(duration), (float(pk[0]), float(pk[1]), float(pk[2])))
        self._gusts.append(gust)
        return gust

    def wall_factor(self, wall_distance: float | None) -> float:
        """Gust amplification ``1 + wall_gain exp(-d / wall_length)`` [1] (1 without a wall)."""
        if wall_distance is None:
            return 1.0
        d = float(wall_distance)
        if math.isnan(d):
            raise ValueError("GustModel: wall_distance is NaN")
        return 1.0 + self.wall_gain * math.exp(-max(d, 0.0) / self.wall_length)

    def velocity(self, t: float, position_ned: ArrayLike, wall_distance: float | None = None) -> FloatArray:
        """Air velocity relative to the ground at time ``t`` and the vehicle's position.

        Args:
            t: Simulated time [s], non-decreasing between calls.
            position_ned: Vehicle position, NED [m], shape ``(3,)``.
            wall_distance: Distance to the nearest wall [m], or ``None`` in the open.

        Returns:
            The air velocity, NED [m/s], shape ``(3,)``.

        Raises:
            ValueError: If ``t`` goes back in time or an input is not finite.
        """
        if self.intensity == 0.0 and not self._gusts:
            return np.zeros(3)
        t = float(t)
        pos = np.asarray(position_ned, dtype=np.float64)
        if not math.isfinite(t) or pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(
                f"GustModel.velocity: need a finite t and position (3,), got {t}, {position_ned!r}"
            )
        p = (float(pos[0]), float(pos[1]), float(pos[2]))
        if self.intensity > 0.0:
            self._advance_turbulence(t, p)
            self._draw_gusts(t)
        elif self._t is not None and t < self._t:
            raise ValueError(f"GustModel.velocity: time went back from {self._t} s to {t} s")
        self._t = t
        self._pos = p
        factor = self.wall_factor(wall_distance)
        vn, ve, vd = self._turb
        for g in self._gusts:
            gn, ge, gd = g.velocity(t)
            vn += factor * gn
            ve += factor * ge
            vd += factor * gd
        self._gusts = [g for g in self._gusts if g.end > t]
        return np.array([vn, ve, vd])

    # ------------------------------------------------------------------------- internals
    def _advance_turbulence(self, t: float, p: tuple[float, float, float]) -> None:
        sh = self.horizontal_ratio * self.intensity
        sig = (sh, sh, self.vertical_ratio * self.intensity)
        noise = self.rng.standard_normal(size=3).tolist()
        if self._t is None:
            self._turb = [sig[k] * noise[k] for k in range(3)]  # stationary start
            return
        dt = t - self._t
        if dt < 0.0:
            raise ValueError(f"GustModel.velocity: time went back from {self._t} s to {t} s")
        dist = math.dist(p, self._pos)
        rho = math.exp(-dt / self.correlation_time - dist / self.correlation_length)
        spread = math.sqrt(max(0.0, 1.0 - rho * rho))
        self._turb = [rho * self._turb[k] + sig[k] * spread * noise[k] for k in range(3)]

    def _draw_interval(self, t: float) -> float:
        if self.gust_rate <= 0.0 or self.intensity == 0.0:
            return math.inf
        return t + float(self.rng.exponential(1.0 / self.gust_rate, size=1)[0])

    def _draw_gusts(self, t: float) -> None:
        while self._next_gust <= t:
            start = self._next_gust
            draw = self.rng.uniform(0.0, 1.0, size=3)
            lo, hi = self.gust_duration
            duration = lo + (hi - lo) * float(draw[0])
            lo, hi = self.gust_peak
            speed = self.intensity * (lo + (hi - lo) * float(draw[1]))
            heading = 2.0 * math.pi * float(draw[2])
            self._gusts.append(
                Gust(start, duration, (speed * math.cos(heading), speed * math.sin(heading), 0.0))
            )
            self._next_gust = self._draw_interval(start)
