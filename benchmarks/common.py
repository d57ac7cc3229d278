"""What every benchmark shares: timing, machine facts, the JSON result file.

Every benchmark takes ``--out DIR`` (default ``benchmarks/results/``) and writes
``DIR/<name>.json``. The records in ``benchmarks/results/`` are committed, so a benchmark
refuses, before it runs, to overwrite one that git tracks unless given ``--force``
(``make bench``, the documented way to regenerate them, passes it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from dvs_rg.core.files import atomic_write_text, json_text

RESULTS = Path(__file__).resolve().parent / "results"


def timed(fn: Callable[[], object]) -> float:
    """Wall seconds of one call of ``fn``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def median(values: list[float]) -> float:
    return statistics.median(values)


def is_committed(path: Path) -> bool:
    """Whether git tracks ``path``; outside a git work tree, whether it is a shipped record."""
    path = Path(path).resolve()
    folder = path.parent if path.parent.is_dir() else RESULTS
    try:
        proc = subprocess.run(["git", "ls-files", "--error-unmatch", str(path)], cwd=folder,
                              capture_output=True, text=True)  # fmt: skip
    except OSError:  # no git: every record shipped in benchmarks/results/ counts
        return path.exists() and path.is_relative_to(RESULTS)
    if proc.returncode != 0 and "not a git repository" in proc.stderr:
        return path.exists() and path.is_relative_to(RESULTS)
    return proc.returncode == 0


def headroom_plan(preset: str, summary: Path = RESULTS / "headroom/summary.json") -> list[float] | None:
    """The headroom study's whole-box plan for ``preset`` (m/s per controlled lane): its fixed
    plan row for the efficiency objective when the search covered the whole box (the row
    records its ``search`` stages); None where it has none."""
    if summary.is_file():
        for row in json.loads(summary.read_text()):
            if (row["scenario"], row["kind"], row["objective"]) == (preset, "fixed", "efficiency") and "search" in row:
                return [round(float(v), 4) for v in row["plan"][0]]
    return None


def other_no_vsl_seeds(rows: list[dict], references: list[dict]) -> list[int]:
    """The seeds of ``rows``' No-VSL episodes that ``references`` lacks or scored otherwise
    (``tts_system`` apart by more than a millionth of itself: an evaluation stores float32, the
    Gymnasium env float64): empty where both ran the same episodes, so that a study's
    committed rows can be paired with an evaluation's."""
    theirs = {r["seed"]: r["tts_system"] for r in references if r["method"] == "no_vsl"}
    return sorted(r["seed"] for r in rows if r["method"] == "no_vsl"
                  and not abs(r["tts_system"] - (t := theirs.get(r["seed"], float("nan")))) <= 1e-6 * max(1.0, abs(t)))  # fmt: skip


def result_path(name: str, out: Path = RESULTS, force: bool = False) -> Path:
    """``out/<name>.json``; :class:`FileExistsError` if that is a committed record and not ``force``."""
    path = Path(out) / f"{name}.json"
    if not force and is_committed(path):
        raise FileExistsError(
            f"{path} is a committed record (tracked by git): pass --out DIR to write elsewhere, "
            "or --force to regenerate it"
        )
    return path


def parse_args(
    parser: argparse.ArgumentParser, name: str, argv: Sequence[str] | None = None
) -> argparse.Namespace:
    """``parser``'s arguments with ``--out DIR`` and ``--force``, the output checked before any
    work is done: a committed record is refused (a one-line usage error) unless ``--force``."""
    parser.prog = f"python -m benchmarks.{name}"
    parser.add_argument("--out", type=Path, default=RESULTS, metavar="DIR",
                        help=f"folder for {name}.json (default: benchmarks/results/, committed records)")  # fmt: skip
    parser.add_argument("--force", action="store_true",
                        help="overwrite a committed record (what `make bench` does)")  # fmt: skip
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        result_path(name, args.out, args.force)
    except FileExistsError as exc:
        parser.error(str(exc))
    return args


def write_result(name: str, figures: dict, args: argparse.Namespace | None = None) -> Path:
    """Print ``figures`` and write them, with the machine and the command, as JSON to
    ``args.out`` (:func:`parse_args`); without ``args``, to ``benchmarks/results/`` unless
    that record is committed (:class:`FileExistsError`)."""
    out, force = (RESULTS, False) if args is None else (args.out, args.force)
    path = result_path(name, out, force)
    argv = getattr(args, "argv", sys.argv[1:])
    record = {
        "benchmark": name,
        "command": " ".join([f"python -m benchmarks.{name}", *argv]),
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "platform": platform.platform(),
            # what else ran: about 0 on a quiet machine, about 2 beside a two-worker training
            "load_1min": round(os.getloadavg()[0], 2),
        },
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        **figures,
    }
    atomic_write_text(path, json_text(record, indent=2) + "\n")
    for key, value in figures.items():
        print(f"{key}: {value}")
    print(f"written: {path}")
    return path


def run_command(command: list[str]) -> float:
    """Run ``command`` in the repository (echoed first, failing loudly); its wall seconds."""
    print("+", " ".join(command), flush=True)
    start = time.perf_counter()
    subprocess.run(command, cwd=RESULTS.parents[1], check=True)
    return time.perf_counter() - start


def load_record(path: Path) -> dict:
    """A study's JSON record (``{}`` if none yet), with its ``wall_s`` table."""
    record = json.loads(path.read_text()) if path.exists() else {}
    record.setdefault("wall_s", {})
    return record


def add_wall(walls: dict, name: str, seconds: float) -> None:
    """Add ``seconds`` to ``walls[name]``: a stage run in several calls (a resumed training, an
    evaluation that reuses kept episodes) records the seconds spent in all of them, not the last's."""
    walls[name] = walls.get(name, 0.0) + seconds


def state_values(runs: Sequence[Path], jobs: int, test_seeds: Sequence[int], journal: Path | None,
                 walls: dict) -> dict[str, dict]:
    """Each run's state's value (``python -m dvs_rg.state_value RUN``, kept in
    ``RUN/state_value.json``; a run that has one is not replayed again), without its rows;
    a PPO run's also sampled with its training noise. ``journal``: the evaluation's kept
    episodes, which hold the policy's test episodes; ``walls`` gets each replay's wall s."""
    out = {}
    for run in runs:
        path = run / "state_value.json"
        if not path.is_file():
            ppo = json.loads((run / "config.json").read_text())["algo"]["name"] == "ppo"
            extra = ["--sampled"] if ppo else []  # what training optimised, beside the mean
            if journal is not None:
                extra += ["--episodes", str(journal)]
            add_wall(walls, f"state_value_{run.name}", run_command(
                [sys.executable, "-m", "dvs_rg.state_value", str(run), "--jobs", str(jobs),
                 "--test-seeds", *map(str, test_seeds), *extra]))  # fmt: skip
        out[run.name] = {k: v for k, v in json.loads(path.read_text()).items() if k != "rows"}
    return out
