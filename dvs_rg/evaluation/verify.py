"""Do the committed results still come out the same? Rerun a sample of their episodes.

``python -m dvs_rg.verify [FOLDER ...] [--per-method K] [--seed S] [--jobs N] [--runs RUN ...]``

For every evaluation folder under the given ones (default ``benchmarks/results``: each
folder with an ``episodes.csv`` and the ``evaluation.json`` that ``dvs_rg.evaluate`` wrote
beside it), the methods are rebuilt from the record (its runs, policy files, fixed plans,
controllers and sensor-fault profile), ``K`` committed rows of every method are drawn at
random (the draw's seed is printed: ``--seed`` repeats it) and their episodes rerun at
today's code. Each rerun row must equal the committed one in every metric (relative
tolerance :data:`RTOL`: the CSV keeps Python's repr of each value, so equal episodes give
equal numbers). What differs is printed with the folder's provenance commit; the exit
status is 1 if any row differs or a folder cannot be checked (a run or policy file it names
is missing, or it was made under another action path).
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from collections import defaultdict
from pathlib import Path

from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.schemas import FaultConfig
from dvs_rg.rollout.action_path import ACTION_PATH, learned

#: Relative tolerance of a rerun metric against its committed value.
RTOL = 1e-9
#: Where the committed results are.
RESULTS = Path("benchmarks/results")
#: The repository's root, where a recorded path under ``benchmarks/results/`` is looked up.
ROOT = Path(__file__).resolve().parents[2]


def local(recorded: str) -> Path:
    """A path an evaluation record names, in this clone: as recorded where it exists, else its
    part from ``benchmarks/results/`` on (a record written in another clone or worktree)."""
    path = Path(recorded)
    marker = f"{RESULTS}/"
    if path.exists() or marker not in str(recorded):
        return path
    return ROOT / str(recorded)[str(recorded).index(marker) :]


def folders(roots: list[Path]) -> list[Path]:
    """The evaluation folders under ``roots``: those holding ``episodes.csv`` and ``evaluation.json``."""
    found = []
    for root in roots:
        for csv in sorted(Path(root).rglob("episodes.csv")):
            if (csv.parent / "evaluation.json").is_file():
                found.append(csv.parent)
    return found


def _controllers(record: dict, names: set[str]) -> list[tuple[str, object]]:
    from dvs_rg.evaluation.methods import variant_policy

    chosen = record.get("controllers")
    if chosen is None:  # a record made before it listed them: the controllers among the rows
        chosen = [v for v in ("mtfc", "mtfc_lanes") if v in names]
    return [(v, variant_policy(v)) for v in chosen]


def _fixed(record: dict, names: set[str]) -> list[list[float]]:
    if "fixed" in record:
        return record["fixed"]
    return [
        [float(v) for v in n[len("fixed[") : -1].split(",")] for n in sorted(names) if n.startswith("fixed[")
    ]


def methods_of(record: dict, rows: list[dict]):
    """The methods of an evaluation record, as ``dvs_rg.evaluate`` built them, by run name."""
    from dvs_rg.evaluation.evaluate import evaluated_methods, with_teleport

    runs = [local(r) for r in record["runs"]]
    files = [local(p) for p in record["policies"][len(runs) :]]
    checkpoint = record.get("checkpoint")
    if checkpoint is None:
        checkpoint = (
            "last"
            if any(Path(p).name == "checkpoint.pt" for p in record["policies"][: len(runs)])
            else "best"
        )
    names = {r["run"] for r in rows}
    methods = evaluated_methods(runs, checkpoint, _fixed(record, names), _controllers(record, names), files)
    methods = with_teleport(methods, record.get("time_to_teleport"))
    return {m.name: m for m in methods}


def sample(rows: list[dict], per_method: int, rng: random.Random) -> list[dict]:
    """``per_method`` rows of every run (at least one), drawn with ``rng``."""
    by_run: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_run[r["run"]].append(r)
    return [r for group in by_run.values() for r in rng.sample(group, min(per_method, len(group)))]


def differences(committed: dict, rerun: dict) -> dict[str, tuple[float, float]]:
    """``{metric: (committed, rerun)}`` where the two rows differ."""
    keys = [k for k in (*COLUMNS, "jammed", "jam_start", "teleports") if k in committed]
    return {k: (committed[k], rerun[k]) for k in keys
            if not math.isclose(committed[k], rerun[k], rel_tol=RTOL, abs_tol=1e-12)}  # fmt: skip


def _refused(problem: str) -> list[str]:
    print(f"  {problem}", flush=True)
    return [problem]


def check_folder(
    folder: Path, per_method: int, rng: random.Random, jobs: int = 1, runs: list[str] | None = None
) -> list[str]:
    """The problems of one folder (empty: every sampled row reproduces); prints a line a row.
    ``runs``: only the rows of these runs (``rg_seed1``, ``no_vsl``, ...)."""
    from dvs_rg.core import provenance
    from dvs_rg.core.distributed import TaskRunner
    from dvs_rg.evaluation.paired import read_episodes
    from dvs_rg.rollout.runner import run_episode

    record = json.loads((folder / "evaluation.json").read_text())
    made = provenance.read(folder).get("commit", "?") if (folder / "provenance.json").is_file() else "?"
    where = f"{folder} (provenance commit {str(made)[:10]})"
    # a run is there while its checkpoint is (archived, its best.pt is gone: policy.pt holds that actor)
    recorded = record["runs"]
    missing = [r for r in recorded if not (local(r) / "checkpoint.pt").is_file()]
    missing += [p for p in record["policies"][len(recorded) :] if not local(p).is_file()]
    if missing:
        return _refused(f"{where}: cannot be checked: {', '.join(missing)} missing")
    rows = [r for r in read_episodes(folder / "episodes.csv") if runs is None or r["run"] in runs]
    if not rows:
        return _refused(f"{where}: no rows of the runs {runs}")
    methods = methods_of(record, rows)
    path = record.get("action_path")
    if path != ACTION_PATH and any(learned(m.policy) for m in methods.values()):
        return _refused(
            f"{where}: made under action path {path!r}, not this code's {ACTION_PATH!r}: regenerate it"
        )
    chosen = sample(rows, per_method, rng)
    unknown = sorted({r["run"] for r in chosen} - set(methods))
    if unknown:
        return _refused(f"{where}: rows of {unknown} match no method of its evaluation.json")
    faults = FaultConfig(**record["faults"])  # the record's defaults where it ran without faults
    tasks = [methods[r["run"]] for r in chosen]
    work = [(m.policy, m.env_cfg, r["seed"], faults) for m, r in zip(tasks, chosen, strict=True)]
    problems = []
    started = time.perf_counter()
    runner = TaskRunner(jobs)
    try:
        for row, (rerun, _) in zip(chosen, runner.imap(run_episode, work), strict=True):
            diff = differences(row, rerun)
            label = f"{row['run']} seed {row['seed']}"
            if diff:
                shown = ", ".join(f"{k} {a:g} committed, {b:g} now" for k, (a, b) in diff.items())
                problems.append(f"{where}: {label}: {shown}")
                print(f"  DIFFERS {label}: {shown}", flush=True)
            else:
                print(f"  ok {label}: tts_system {rerun['tts_system']:.2f}", flush=True)
    finally:
        runner.close()
    print(f"  {len(chosen)} episodes in {time.perf_counter() - started:.0f} s", flush=True)
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.verify", description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="*", type=Path, default=[RESULTS],
                        help="result folders, searched for evaluation folders (default benchmarks/results)")  # fmt: skip
    parser.add_argument(
        "--per-method", type=int, default=1, help="rows rerun per method of each folder (default 1)"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="the draw's seed (default: a fresh one, printed)"
    )
    parser.add_argument("--jobs", type=int, default=1, help="parallel episode processes")
    parser.add_argument("--runs", nargs="+", default=None, metavar="RUN",
                        help="only the rows of these runs (rg_seed1, no_vsl, ...): a quick check of one folder")  # fmt: skip
    args = parser.parse_args(argv)
    if args.per_method < 1:
        parser.error(f"--per-method={args.per_method} is not allowed: at least 1 row per method")
    if args.jobs < 1:
        parser.error(f"--jobs={args.jobs} is not allowed: at least 1 process")
    found = folders(args.folders)
    if not found:
        parser.error(
            f"no evaluation folder (episodes.csv beside evaluation.json) under {[str(f) for f in args.folders]}"
        )
    seed = random.SystemRandom().randrange(2**31) if args.seed is None else args.seed
    print(f"[verify] {len(found)} evaluation folders, {args.per_method} row(s) a method, draw seed {seed} "
          f"(--seed {seed} repeats it)", flush=True)  # fmt: skip
    rng = random.Random(seed)
    problems = []
    for folder in found:
        print(f"{folder}:", flush=True)
        problems += check_folder(folder, args.per_method, rng, args.jobs, args.runs)
    if problems:
        print(f"[verify] {len(problems)} problem(s):", *problems, sep="\n", file=sys.stderr)
        return 1
    print(f"[verify] every sampled row of {len(found)} folders reproduces (draw seed {seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
