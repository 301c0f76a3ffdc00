"""TUM trajectory files: one pose a line, ``timestamp x y z qx qy qz qw`` (the format ``evo`` reads).

Planar poses ``(x, y, theta)`` are written with ``z = 0`` and the quaternion of a rotation by
``theta`` about the vertical axis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray


def planar_to_tum(timestamps: ArrayLike, poses: ArrayLike) -> NDArray[np.float64]:
    """Rows ``timestamp x y z qx qy qz qw`` of planar poses, shape ``(n, 8)``.

    Args:
        timestamps: Times, shape ``(n,)`` [s].
        poses: ``(x, y, theta)``, shape ``(n, 3)`` [m, m, rad].
    """
    t = np.asarray(timestamps, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape != (len(t), 3):
        raise ValueError(f"poses must be ({len(t)}, 3) for {len(t)} timestamps, got {p.shape}")
    half = 0.5 * p[:, 2]
    zero = np.zeros(len(t))
    return np.column_stack([t, p[:, 0], p[:, 1], zero, zero, zero, np.sin(half), np.cos(half)])


def write_tum(path: str | Path, timestamps: ArrayLike, poses: ArrayLike) -> Path:
    """Write planar poses as a TUM trajectory file.

    Args:
        path: Output file (its folder is created).
        timestamps: Times, shape ``(n,)`` [s].
        poses: ``(x, y, theta)``, shape ``(n, 3)`` [m, m, rad].

    Returns:
        The path written.
    """
    rows = planar_to_tum(timestamps, poses)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"{r[0]:.6f} " + " ".join(f"{v:.9g}" for v in r[1:]) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def read_tum_planar(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Read a TUM file back as ``(timestamps (n,), poses (n, 3))``, the heading from the quaternion."""
    rows = np.loadtxt(path, ndmin=2)
    if rows.shape[1] != 8:
        raise ValueError(f"{path}: TUM lines have 8 fields, found {rows.shape[1]}")
    qx, qy, qz, qw = rows[:, 4:8].T
    theta = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy**2 + qz**2))
    return rows[:, 0], np.column_stack([rows[:, 1], rows[:, 2], theta])
