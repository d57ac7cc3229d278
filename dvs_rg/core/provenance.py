"""Where a result came from: ``provenance.json`` beside it (the commit, the command, the seeds,
the date and the results version), written by every command that writes results.

``RESULTS_VERSION`` is the version of the code as far as results go: a change that alters
what a committed result would be (a learner's update, a metric's definition, an episode's
dynamics) bumps it, and ``tests/test_provenance.py`` then names every committed result folder
that is older. The equal-rows and equal-history tests are what make such a change visible.
"""

from __future__ import annotations

import datetime as dt
import json
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

from dvs_rg.core.files import atomic_write_text, content_hash, json_text

#: 1: the PPO log-prob fix and the KL early stop, the ``tts_system``, ``trips`` and
#: ``tst_paper`` metrics, the compiled readings (issue 24's line between old and current).
RESULTS_VERSION = 1
RECORD = "provenance.json"
ROOT = Path(__file__).resolve().parents[2]
#: What the results depend on: a working tree that differs here is recorded as "+dirty".
CODE = ("dvs_rg", "conf", "sumo", "benchmarks/*.py")


def commit() -> str | None:
    """The checkout's commit, ``+dirty`` where the code differs from it; None outside git."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True)
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *CODE], cwd=ROOT,
                                capture_output=True, text=True, check=True)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return None
    return head.stdout.strip() + ("+dirty" if status.stdout.strip() else "")


def this_command() -> list[str]:
    """This process's command as typed: ``python -m dvs_rg.evaluate ...`` (not the module's path)."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    head = ["python", "-m", spec.name] if spec is not None and spec.name else ["python", sys.argv[0]]
    return [*head, *sys.argv[1:]]


def record(command: list[str] | None = None, seeds: Iterable[int] = (), **extra) -> dict:
    """The provenance of a result made now by ``command`` (default: this process's) on ``seeds``."""
    argv = command if command is not None else this_command()
    return {
        "results_version": RESULTS_VERSION,
        "commit": commit(),
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "command": " ".join(argv),
        "seeds": sorted({int(s) for s in seeds}),
        **extra,
    }


#: The files whose contents a record covers (figures are left out: their bytes may vary).
COVERED = (".csv", ".json", ".md")


def digest(folder: Path) -> str:
    """A hash of the tables and records directly in ``folder`` (not its record or subfolders)."""
    files = sorted(p for p in Path(folder).iterdir() if p.is_file() and p.suffix in COVERED and p.name != RECORD)
    return content_hash([p.name for p in files] + files)


def write(folder: Path, command: list[str] | None = None, seeds: Iterable[int] = (), **extra) -> Path:
    """Write ``folder/provenance.json`` (crash-safe) for the results just written there; the path.

    A rerun that reproduced the same tables keeps the record as it was (its commit and date are
    those of the results), so re-running a study on committed results changes no file."""
    path = Path(folder) / RECORD
    new = {**record(command, seeds, **extra), "digest": digest(folder)}
    if path.is_file():
        old = json.loads(path.read_text())
        if {k: old.get(k) for k in ("digest", "results_version")} == {k: new[k] for k in ("digest", "results_version")}:
            return path
    atomic_write_text(path, json_text(new, indent=1) + "\n")
    return path


def amend(folder: Path, command: list[str] | None = None) -> Path:
    """After ``command`` (default: this process's) wrote more results into ``folder``, which
    another command made: its record keeps the first command and lists this one under
    ``then`` (commit, command, date), with the digest of the folder as it is now. Unchanged
    where the folder is as the record covers it; a folder without a record gets one."""
    path = Path(folder) / RECORD
    if not path.is_file():
        return write(folder, command)
    old = json.loads(path.read_text())
    now = digest(folder)
    if old.get("digest") == now:
        return path
    step = {k: v for k, v in record(command).items() if k in ("commit", "date", "command")}
    new = {**old, "then": [*old.get("then", []), step], "digest": now}
    atomic_write_text(path, json_text(new, indent=1) + "\n")
    return path


def read(folder: Path) -> dict:
    """The record of ``folder``, or of the nearest folder above it that has one."""
    folder = Path(folder).resolve()
    for candidate in (folder, *folder.parents):
        if (candidate / RECORD).is_file():
            return json.loads((candidate / RECORD).read_text())
        if candidate == ROOT:
            break
    raise FileNotFoundError(f"no {RECORD} in {folder} or a folder above it")
