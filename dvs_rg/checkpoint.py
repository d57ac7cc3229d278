"""Checkpoints: written atomically, with the config and a format version."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from dvs_rg.files import atomic_path

FORMAT = "dvs-rg-checkpoint"
VERSION = 1
#: The policy of the best validation return, beside ``checkpoint.pt`` (the last one).
BEST = "best.pt"


class CheckpointError(RuntimeError):
    """A checkpoint file that cannot be read: truncated, foreign or of another version."""


def save_checkpoint(path: Path, state: dict[str, Any]) -> Path:
    """Write ``state`` to ``path`` via a temporary file and a rename: never half-written."""
    with atomic_path(Path(path)) as tmp:
        torch.save({"format": FORMAT, "version": VERSION, **state}, tmp)
    return Path(path)


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint; a missing, truncated or foreign file gets a clear error."""
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoint.pt"
    if not path.exists():
        raise CheckpointError(
            f"resume={str(path)!r}: no checkpoint there (a run folder or its checkpoint.pt)"
        )
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except (EOFError, RuntimeError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError) as exc:
        raise CheckpointError(f"{path} is not a readable checkpoint (truncated or corrupt): {exc}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a dvs-rg checkpoint (no format tag {FORMAT!r})")
    if state.get("version") != VERSION:
        raise CheckpointError(
            f"{path} has checkpoint version {state.get('version')}; this dvs-rg reads {VERSION}"
        )
    return state
