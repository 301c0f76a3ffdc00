"""PyBullet without its console chatter.

PyBullet's C code prints its build time when the module is imported and ``argv[0]=`` when a
client connects, straight to the process's standard streams, where it mixes with a program's own
output (a metrics table, say). :func:`quiet_stdout` silences them around such calls;
``from uav_envs.bullet import pybullet`` imports the module that way.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Send what C code writes to file descriptors 1 and 2 to ``os.devnull`` for the duration.

    PyBullet writes its banners to either, depending on whether the output is a terminal.
    Python's own streams are flushed first, so nothing written before is lost, and Python
    exceptions are reported after the streams are back. Streams without a file descriptor (an
    embedding host) are left alone.
    """
    fds = []
    for stream in (sys.__stdout__, sys.__stderr__):
        with contextlib.suppress(AttributeError, OSError, ValueError):
            if stream is not None:
                stream.flush()
                fds.append(stream.fileno())
    saved = [os.dup(fd) for fd in fds]
    try:
        with open(os.devnull, "w") as devnull:
            for fd in fds:
                os.dup2(devnull.fileno(), fd)
        yield
    finally:
        _flush_c_stdio()
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (what ``printf`` left there goes where fd 1 points now)."""
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


with quiet_stdout():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

__all__ = ["BulletClient", "pybullet", "quiet_stdout"]
