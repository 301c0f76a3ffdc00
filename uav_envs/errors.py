"""Errors shared by the environment configuration and the sensor registry."""

from __future__ import annotations


class EnvConfigError(ValueError):
    """An environment keyword has an invalid value; the message names it and what is allowed."""


__all__ = ["EnvConfigError"]
