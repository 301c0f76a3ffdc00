"""Scores of an odometry trajectory against a reference, computed by ``evo``.

- relative pose error (RPE) of the translation over pose pairs about 1 m of travel apart, from every
  pose, keeping the relations that span under 30 s: the short-span error [m];
- RPE over 10 m of travel divided by 10: the drift per metre travelled [m/m];
- absolute pose error (APE) of the translation with the first poses aligned: how far the run ends
  up from the reference [m].

``evo`` (``evo.core.trajectory``, ``evo.core.sync``, ``evo.core.metrics``) is a core dependency of
the project; it is imported here only, so that the odometry itself does not need it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from baselines.datasets.tum import planar_to_tum


@dataclass(frozen=True)
class OdometryScore:
    """Scores of one trajectory (see the module docstring).

    Attributes:
        rpe_short_mean: Mean translational RPE over ~1 m spans shorter than 30 s [m] (NaN where
            the run has no such span).
        rpe_short_std: Its standard deviation [m].
        rpe_short_relations: Relations averaged.
        drift_per_metre: Mean translational RPE over 10 m spans, divided by 10 [m/m].
        ape_rmse: RMS translational APE, first poses aligned [m].
        ape_max: Largest translational APE [m].
        path_length: Length of the reference path [m].
        poses: Poses matched in time.
    """

    rpe_short_mean: float
    rpe_short_std: float
    rpe_short_relations: int
    drift_per_metre: float
    ape_rmse: float
    ape_max: float
    path_length: float
    poses: int

    def as_dict(self) -> dict[str, float | int]:
        """The scores as a flat dictionary."""
        return asdict(self)


def to_evo(timestamps: ArrayLike, poses: ArrayLike) -> object:
    """An ``evo`` ``PoseTrajectory3D`` of planar poses ``(n, 3)`` [m, m, rad] at ``timestamps`` [s]."""
    from evo.core.trajectory import PoseTrajectory3D

    rows = planar_to_tum(timestamps, poses)
    return PoseTrajectory3D(
        positions_xyz=rows[:, 1:4], orientations_quat_wxyz=rows[:, [7, 4, 5, 6]], timestamps=rows[:, 0]
    )


def score(
    timestamps: ArrayLike,
    estimate: ArrayLike,
    reference: ArrayLike,
    short_span: float = 1.0,
    max_span_time: float = 30.0,
    drift_span: float = 10.0,
) -> OdometryScore:
    """Score an estimated planar trajectory against a reference one with ``evo``.

    Args:
        timestamps: Times of both trajectories, shape ``(n,)`` [s].
        estimate: Estimated poses ``(x, y, theta)``, shape ``(n, 3)``, in any frame [m, m, rad].
        reference: Reference poses, shape ``(n, 3)`` [m, m, rad]; rows with a non-finite value
            (scans the reference does not cover) are left out, with the estimate's poses there.
        short_span: Travel between the poses of a short-span relation [m].
        max_span_time: Short-span relations spanning this long or longer are left out [s].
        drift_span: Travel of the drift relations [m].

    Returns:
        The :class:`OdometryScore`.
    """
    from evo.core import metrics, sync

    t = np.asarray(timestamps, dtype=np.float64)
    reference = np.asarray(reference, dtype=np.float64)
    estimate = np.asarray(estimate, dtype=np.float64)
    covered = np.all(np.isfinite(reference), axis=1)
    if not covered.all():
        if np.count_nonzero(covered) < 2:
            raise ValueError("the reference covers fewer than 2 poses: nothing to score")
        t, reference, estimate = t[covered], reference[covered], estimate[covered]
    ref, est = sync.associate_trajectories(to_evo(t, reference), to_evo(t, estimate), max_diff=1e-3)
    est.align_origin(ref)
    length = float(ref.path_length)

    rpe = metrics.RPE(
        metrics.PoseRelation.translation_part,
        delta=short_span,
        delta_unit=metrics.Unit.meters,
        all_pairs=True,
        pairs_from_reference=True,
    )
    from evo.core.filters import FilterException

    try:
        rpe.process_data((ref, est))
    except FilterException:  # no pose pair that far apart (a run shorter than the span)
        errors = np.zeros(0)
        pairs = np.zeros((0, 2), dtype=int)
    else:
        # The same pose pairs evo used, in the same order, to keep those spanning under max_span_time.
        pairs = np.asarray(
            metrics.id_pairs_from_delta(
                ref.poses_se3, short_span, metrics.Unit.meters, rpe.rel_delta_tol, all_pairs=True
            )
        ).reshape(-1, 2)
        errors = np.asarray(rpe.error)
    ts = np.asarray(ref.timestamps)
    if len(pairs) == len(errors) and len(pairs):
        errors = errors[(ts[pairs[:, 1]] - ts[pairs[:, 0]]) < max_span_time]

    drift = float("nan")
    if length > 2 * drift_span:
        rpe_long = metrics.RPE(
            metrics.PoseRelation.translation_part,
            delta=drift_span,
            delta_unit=metrics.Unit.meters,
            all_pairs=True,
            pairs_from_reference=True,
        )
        rpe_long.process_data((ref, est))
        drift = float(np.mean(rpe_long.error)) / drift_span

    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    return OdometryScore(
        rpe_short_mean=float(np.mean(errors)) if errors.size else float("nan"),
        rpe_short_std=float(np.std(errors)) if errors.size else float("nan"),
        rpe_short_relations=int(errors.size),
        drift_per_metre=drift,
        ape_rmse=float(ape.get_statistic(metrics.StatisticsType.rmse)),
        ape_max=float(ape.get_statistic(metrics.StatisticsType.max)),
        path_length=length,
        poses=int(ref.num_poses),
    )
