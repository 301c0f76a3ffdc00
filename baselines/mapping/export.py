"""PLY export of 3-D maps and point clouds (section 9.3.3), and the thesis's colouring by height.

:func:`write_ply` writes vertices ``x, y, z`` (float32) with optional ``red, green, blue``
(uchar), ASCII or binary little-endian, which MeshLab, CloudCompare, Open3D and Blender open.
Coordinates are written as given (the map's NED frame: ``z`` down); pass ``up=True`` to write
``(x, -y, -z)`` (north, west, up) for viewers that expect ``z`` up.
:func:`read_ply` reads back what :func:`write_ply` writes (vertex elements of float and uchar
properties only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Colours of section 9.3.3 from the floor up: grey, then green, then blue (RGB in [0, 1]).
HEIGHT_COLORS: tuple[tuple[float, float, float], ...] = ((0.5, 0.5, 0.5), (0.1, 0.7, 0.2), (0.1, 0.3, 0.9))


def height_colors(
    heights: ArrayLike, low: float | None = None, high: float | None = None
) -> NDArray[np.uint8]:
    """RGB colours by height, grey at ``low``, green half way, blue at ``high`` (section 9.3.3).

    Args:
        heights: Heights above the floor [m] (``-z_ned``), shape ``(n,)``.
        low: Height of grey [m] (default the smallest).
        high: Height of blue [m] (default the largest).

    Returns:
        ``uint8`` colours, shape ``(n, 3)``.
    """
    h = np.asarray(heights, dtype=np.float64).reshape(-1)
    if h.size == 0:
        return np.zeros((0, 3), dtype=np.uint8)
    lo = float(h.min()) if low is None else float(low)
    hi = float(h.max()) if high is None else float(high)
    u = np.clip((h - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.zeros_like(h)
    stops = np.linspace(0.0, 1.0, len(HEIGHT_COLORS))
    table = np.asarray(HEIGHT_COLORS)
    rgb = np.column_stack([np.interp(u, stops, table[:, c]) for c in range(3)])
    return np.asarray(np.round(255.0 * rgb), dtype=np.uint8)


def write_ply(
    path: str | Path,
    points: ArrayLike,
    colors: ArrayLike | None = None,
    binary: bool = True,
    up: bool = False,
    comment: str | None = None,
) -> Path:
    """Write a point cloud as PLY.

    Args:
        path: File to write.
        points: ``(x, y, z)`` [m], shape ``(n, 3)``.
        colors: ``uint8`` RGB, shape ``(n, 3)``, or ``None``.
        binary: Binary little-endian (default) or ASCII.
        up: Write ``(x, -y, -z)``: NED to a right-handed ``z``-up frame.
        comment: One line of comment for the header.

    Returns:
        The path written.

    Raises:
        ValueError: For wrong shapes, non-finite points or colours outside ``0..255``.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"write_ply: points must be a finite (n, 3) array, got shape {p.shape}")
    if up:
        p = p * np.array([1.0, -1.0, -1.0])
    c: NDArray[np.uint8] | None = None
    if colors is not None:
        c_in = np.asarray(colors)
        if c_in.shape != p.shape or np.any(c_in < 0) or np.any(c_in > 255):
            raise ValueError(f"write_ply: colors must be (n, 3) values in 0..255, got shape {c_in.shape}")
        c = c_in.astype(np.uint8)
    header = ["ply", f"format {'binary_little_endian' if binary else 'ascii'} 1.0"]
    if comment:
        header.append("comment " + " ".join(comment.splitlines()))
    header += [f"element vertex {len(p)}", "property float x", "property float y", "property float z"]
    if c is not None:
        header += ["property uchar red", "property uchar green", "property uchar blue"]
    header.append("end_header")
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if c is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    rec = np.empty(len(p), dtype=np.dtype(fields))
    rec["x"], rec["y"], rec["z"] = p[:, 0], p[:, 1], p[:, 2]
    if c is not None:
        rec["red"], rec["green"], rec["blue"] = c[:, 0], c[:, 1], c[:, 2]
    out = Path(path)
    with out.open("wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        if binary:
            f.write(rec.tobytes())
        else:
            for row in rec:
                xyz = " ".join(f"{float(row[k]):.6g}" for k in ("x", "y", "z"))
                rgb = "" if c is None else " " + " ".join(str(int(row[k])) for k in ("red", "green", "blue"))
                f.write((xyz + rgb + "\n").encode("ascii"))
    return out


_PLY_TYPES = {"float": "<f4", "float32": "<f4", "double": "<f8", "uchar": "u1", "uint8": "u1"}


def read_ply(path: str | Path) -> tuple[FloatArray, NDArray[np.uint8] | None]:
    """Read the vertices of a PLY file written by :func:`write_ply`.

    Args:
        path: File to read.

    Returns:
        ``points`` ``(n, 3)`` [m] and ``colors`` ``(n, 3)`` uint8 (``None`` without colour).

    Raises:
        ValueError: For a file that is not such a PLY (names what was wrong).
    """
    data = Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise ValueError(f"read_ply: {path} is not a PLY file (no 'ply' magic or 'end_header')")
    lines = data[:end].decode("ascii").splitlines()
    body = data[end + len(b"end_header\n") :]
    fmt, n, props = "", -1, []
    for line in lines[1:]:
        words = line.split()
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            if words[1] != "vertex":
                raise ValueError(f"read_ply: only vertex elements are supported, got {words[1]!r}")
            n = int(words[2])
        elif words[0] == "property":
            if words[1] not in _PLY_TYPES:
                raise ValueError(f"read_ply: unsupported property type {words[1]!r}")
            props.append((words[2], _PLY_TYPES[words[1]]))
    if fmt not in ("ascii", "binary_little_endian") or n < 0:
        raise ValueError(f"read_ply: unsupported format {fmt!r} or no vertex count")
    dtype = np.dtype(props)
    if fmt == "binary_little_endian":
        if len(body) != n * dtype.itemsize:
            raise ValueError(f"read_ply: expected {n * dtype.itemsize} bytes of vertices, got {len(body)}")
        rec = np.frombuffer(body, dtype=dtype, count=n)
    else:
        rows = body.decode("ascii").split("\n")
        rows = [r for r in rows if r.strip()]
        if len(rows) != n:
            raise ValueError(f"read_ply: header says {n} vertices, the body has {len(rows)}")
        table = np.array([r.split() for r in rows], dtype=np.float64).reshape(n, len(props))
        rec = np.empty(n, dtype=dtype)
        for i, (name, _) in enumerate(props):
            rec[name] = table[:, i]
    names = dtype.names or ()
    pts = np.column_stack([rec["x"], rec["y"], rec["z"]]).astype(np.float64)
    col = (
        np.column_stack([rec["red"], rec["green"], rec["blue"]]).astype(np.uint8) if "red" in names else None
    )
    return pts, col
