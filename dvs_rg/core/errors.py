"""Errors that name the bad value and what is allowed."""

from __future__ import annotations

import os
from pathlib import Path


class ConfigError(ValueError):
    """A user-facing parameter has a value that is not allowed."""


class CheckpointError(RuntimeError):
    """A checkpoint file that cannot be read: truncated, foreign or of another version."""


class WorkerFailure(RuntimeError):
    """SUMO workers crashed or hung more often than ``env.max_worker_restarts`` allows."""


class SumoNotFoundError(RuntimeError):
    """A SUMO binary (sumo, netconvert) or the libsumo module is missing."""


def check(condition: bool, key: str, value: object, allowed: str) -> None:
    """Raise :class:`ConfigError` naming ``key``, ``value`` and ``allowed`` unless ``condition``."""
    if not condition:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")


def check_out_dir(path: Path, key: str = "--out") -> None:
    """Raise :class:`ConfigError` naming ``key`` unless ``path`` is a folder or can be made
    one: no file in its way, and its nearest existing folder writable."""
    path = Path(path)
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        what = "it" if existing == path else str(existing)
        raise ConfigError(f"{key}={str(path)!r} is not allowed: {what} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"{key}={str(path)!r} is not allowed: {existing} is not writable")
