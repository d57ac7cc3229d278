"""File helpers: the cache folder, content hashes, crash-safe writes and strict JSON."""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def cache_dir(create: bool = True) -> Path:
    """Folder for built networks, demand files and warm-up states (``$DVS_RG_CACHE``, else
    ``~/.cache/dvs-rg``; ``python -m dvs_rg.cache show|clear``), made unless ``create`` is false."""
    path = Path(os.environ.get("DVS_RG_CACHE") or Path.home() / ".cache" / "dvs-rg")
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def content_hash(parts: Iterable[str | bytes | Path], length: int = 16) -> str:
    """Hex digest over strings, bytes and the contents of files, in order."""
    digest = hashlib.sha256()
    for part in parts:
        if isinstance(part, Path):
            data = part.read_bytes()
        elif isinstance(part, str):
            data = part.encode()
        else:
            data = part
        digest.update(len(data).to_bytes(8, "little"))
        digest.update(data)
    return digest.hexdigest()[:length]


def current_umask() -> int:
    """The process's umask, read without changing it where the system shows it (Linux)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    # elsewhere set and restore it; another thread creating a file meanwhile gets 0600, never 0666
    umask = os.umask(0o077)
    os.umask(umask)
    return umask


@contextmanager
def atomic_path(target: Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    A crash or an exception leaves ``target`` as it was (absent or complete), never half-written.
    ``suffix`` ends the temporary name, for writers that choose a format by extension.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():  # mkstemp makes 0600: give the file the mode a plain open() would
            os.chmod(tmp_path, 0o666 & ~current_umask())
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_text(target: Path, text: str) -> None:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text)


def finite_or_none(value: Any) -> Any:
    """``value`` with every NaN or ±inf float, at any depth of its dicts, lists and tuples, as
    ``None``: a number that does not exist (the interval of one seed, a change against a mean
    of zero)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def json_text(value: Any, indent: int | None = 1, default: Callable[[Any], Any] | None = None,
              sort_keys: bool = False) -> str:  # fmt: skip
    """``value`` as strict JSON, which every reader takes: ``json.dumps`` with a number that
    does not exist written as ``null`` (:func:`finite_or_none`), where Python would write
    ``NaN``, which jq, JavaScript and most other readers refuse."""
    return json.dumps(finite_or_none(value), indent=indent, default=default, sort_keys=sort_keys,
                      allow_nan=False)  # fmt: skip
