"""Errors that name the bad value and what is allowed."""

from __future__ import annotations


class ConfigError(ValueError):
    """A user-facing parameter has a value that is not allowed."""


class SumoNotFoundError(RuntimeError):
    """A SUMO binary (sumo, netconvert) or the libsumo module is missing."""


def check(condition: bool, key: str, value: object, allowed: str) -> None:
    """Raise :class:`ConfigError` naming ``key``, ``value`` and ``allowed`` unless ``condition``."""
    if not condition:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")
