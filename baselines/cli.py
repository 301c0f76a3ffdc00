"""Checks shared by the command-line tools (``uav-evaluate``, ``uav-bench``, ``train``, ``python -m
baselines.odometry``, ``python -m baselines.slam``), and their outputs written all or nothing
(:func:`staged_outputs`)."""

from __future__ import annotations

import argparse
import os
import secrets
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path


class OutputPathError(ValueError):
    """An output file named on the command line cannot be written."""


def check_output_path(option: str, path: str | Path, suffixes: Sequence[str] | None = None) -> Path:
    """Check that an output file can be written, before any work is done.

    The file's folder is created if missing, and the file is opened for writing (a file that was
    not there is removed again; one that was is left as it was).

    Args:
        option: The option, for the message (``"--json"``).
        path: The output file.
        suffixes: Accepted file name endings (lower case, with the dot), or ``None`` for any.

    Returns:
        The path.

    Raises:
        OutputPathError: Naming the option and the path, for a wrong ending, a folder, or a
            file that cannot be created there.
    """
    out = Path(path)
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise OutputPathError(
            f"{option} {path}: unsupported file type {out.suffix or '(none)'!r}; "
            f"use one of {', '.join(suffixes)}"
        )
    if out.is_dir():
        raise OutputPathError(f"{option} {path}: is a folder, not a file")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        existed = out.exists()
        with out.open("ab"):
            pass
        if not existed:
            out.unlink()
    except OSError as exc:
        raise OutputPathError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None
    return out


def plot_suffixes() -> tuple[str, ...]:
    """The file endings matplotlib writes a figure as (``.pdf``, ``.png``, ``.svg``, ...), sorted."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(f".{ext}" for ext in FigureCanvasBase.get_supported_filetypes()))


def check_output_paths(
    outputs: Mapping[str, tuple[str | Path | None, Sequence[str] | None]],
) -> dict[str, Path]:
    """:func:`check_output_path` on each output given, and that no two of them are one file.

    Args:
        outputs: ``(path, suffixes)`` by option (``{"--plot": (args.plot, plot_suffixes())}``);
            a ``None`` path (the option not given) is left out.

    Returns:
        The paths given, by option.

    Raises:
        OutputPathError: Naming the option and the path, as :func:`check_output_path`, or the
            two options that name the same file.
    """
    checked: dict[str, Path] = {}
    for option, (path, suffixes) in outputs.items():
        if path is None:
            continue
        out = check_output_path(option, path, suffixes)
        for other, seen in checked.items():
            if seen.resolve() == out.resolve():
                raise OutputPathError(f"{option} {path}: the same file as {other}")
        checked[option] = out
    return checked


def trajectory_outputs(
    parser: argparse.ArgumentParser, trajectory: Path | None, plot: Path | None, json: Path | None
) -> dict[str, Path]:
    """The log commands' ``--trajectory``, ``--plot`` and ``--json`` checked before the log is
    read (:func:`check_output_paths`; a figure ending for the plot), by option; a bad one ends
    the command through ``parser.error`` (status 2)."""
    try:
        return check_output_paths(
            {
                "--trajectory": (trajectory, None),
                "--plot": (plot, plot_suffixes() if plot is not None else None),
                "--json": (json, None),
            }
        )
    except OutputPathError as exc:
        parser.error(str(exc))


def partial_path(out: Path) -> Path:
    """A temporary file beside ``out`` to write it to before it is moved onto ``out``:
    ``.<name>.<random>.partial<suffix>``, in the same folder (one file system, so the move is a
    rename) and with the same ending (a writer that picks its format by it picks the same)."""
    return out.with_name(f".{out.name}.{secrets.token_hex(4)}.partial{out.suffix}")


@contextmanager
def staged_outputs(outputs: Mapping[str, Path]) -> Iterator[dict[str, Path]]:
    """Temporary files to write the outputs to, moved over the outputs only when the block completes.

    Each temporary file lies in its output's folder, as ``.<name>.<random>.partial<suffix>``
    (the same ending, so a plotting library picks the same format), and is moved with
    :func:`os.replace`, a rename within one file system: an output holds either its old
    content or the complete new one. If the block raises, the temporary files are removed and
    every output is left as it was, so a run that fails never replaces an existing file.

    Args:
        outputs: The output files by option (:func:`check_output_paths`).

    Yields:
        The temporary file of each output, by the same keys; one the block did not write is
        not moved.
    """
    staged = {key: partial_path(out) for key, out in outputs.items()}
    try:
        yield dict(staged)
        for key, partial in staged.items():
            if partial.exists():
                os.replace(partial, outputs[key])
    finally:
        for partial in staged.values():
            partial.unlink(missing_ok=True)
