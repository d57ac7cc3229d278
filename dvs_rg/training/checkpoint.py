"""Checkpoints: written atomically, with the config and a format version.

torch loads when a checkpoint is read or written, not with this module: a resume of a
missing or foreign file is refused before it does (``python -m dvs_rg.train``)."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path
from typing import Any

from dvs_rg.core.errors import CheckpointError
from dvs_rg.core.files import atomic_path

FORMAT = "dvs-rg-checkpoint"
VERSION = 1
#: The policy of the best validation score (``logger.select``), beside ``checkpoint.pt`` (the last one).
BEST = "best.pt"


def save_checkpoint(path: Path, state: dict[str, Any]) -> Path:
    """Write ``state`` to ``path`` via a temporary file and a rename: never half-written."""
    import torch

    with atomic_path(Path(path)) as tmp:
        torch.save({"format": FORMAT, "version": VERSION, **state}, tmp)
    return Path(path)


#: What every checkpoint holds (``best.pt`` too), and what ``checkpoint.pt`` adds for resuming.
REQUIRED: dict[str, type | tuple[type, ...]] = {
    "actor": dict,
    "iteration": int,
    "frames": int,
    "config": dict,
}
RESUME: dict[str, type | tuple[type, ...]] = {"learner": dict, "history": list}
#: The saved config's keys that evaluation and resuming read.
CONFIG: dict[str, type | tuple[type, ...]] = {
    "env": dict,
    "model": dict,
    "algo": dict,
    "experiment": str,
    "seed": int,
}


def safe_load(path: Path, what: str = "checkpoint") -> Any:
    """``torch.load`` of tensors and plain data only; an unsafe, truncated or corrupt file is a
    :class:`CheckpointError` (``what`` names the kind of file in the message)."""
    if not _torch_file(Path(path)):
        raise CheckpointError(f"{path} is not a {what}: not a file that torch.save wrote")
    import torch

    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        if "weights_only" in str(exc) or "Weights only" in str(exc):
            found = [line for line in str(exc).splitlines() if "GLOBAL" in line or "Unsupported" in line]
            raise CheckpointError(
                f"{path} was refused: it holds objects other than tensors and plain data, which "
                "could run code when loaded (dvs-rg loads with torch.load(weights_only=True))"
                + (f": {found[0].strip()}" if found else "")
            ) from None
        raise CheckpointError(f"{path} is not a readable {what} (truncated or corrupt): {exc}") from None
    except (EOFError, RuntimeError, zipfile.BadZipFile, ValueError) as exc:
        raise CheckpointError(f"{path} is not a readable {what} (truncated or corrupt): {exc}") from None
    except OSError as exc:  # a zip cut inside a record: torch's reader seeks past the end (EINVAL)
        raise CheckpointError(
            f"{path} is not a readable {what} (truncated or corrupt): {exc.strerror or exc}"
        ) from None


def _torch_file(path: Path) -> bool:
    """Whether ``path`` starts as torch.save's output does: a zip archive (perhaps truncated,
    which torch.load then reports), or a legacy pickle."""
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except OSError as exc:
        raise CheckpointError(f"{path} cannot be read: {exc.strerror}") from None
    return head == b"PK\x03\x04" or head[:1] == b"\x80"


def load_checkpoint(path: Path, resume: bool = False) -> dict[str, Any]:
    """Read a checkpoint; a missing, truncated, foreign or unsafe file gets a clear error.

    Only tensors and plain data are unpickled (``torch.load(weights_only=True)``): a file
    that holds anything else, such as an object that would run code when loaded, is
    refused before any of it runs. With ``resume`` the learner's state must be there too.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoint.pt"
    if not path.exists():
        raise CheckpointError(
            f"resume={str(path)!r}: no checkpoint there (a run folder or its checkpoint.pt)"
        )
    state = safe_load(path, "checkpoint")
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a dvs-rg checkpoint (no format tag {FORMAT!r})")
    if state.get("version") != VERSION:
        raise CheckpointError(
            f"{path} has checkpoint version {state.get('version')}; this dvs-rg reads {VERSION}"
        )
    require_keys(path, state, {**REQUIRED, **(RESUME if resume else {})}, "")
    require_keys(path, state["config"], CONFIG, "config.")
    return state


def require_keys(path: Path, state: dict, keys: dict, prefix: str) -> None:
    """Each of ``keys`` is in ``state`` with its type, else a :class:`CheckpointError` naming it."""
    for key, kind in keys.items():
        if key not in state:
            raise CheckpointError(
                f"{path}: key {prefix + key!r} is missing; a dvs-rg checkpoint holds "
                f"{', '.join(prefix + k for k in keys)}"
            )
        value = state[key]
        if not isinstance(value, kind) or isinstance(value, bool):
            names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            raise CheckpointError(f"{path}: key {prefix + key!r} is a {type(value).__name__}, not a {names}")
