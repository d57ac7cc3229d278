"""DVS-RG with the congested preset's settings on the paper's merge: what do they gain there?

``python -m benchmarks.paper_merge [--stage all|train|evaluate] [--seeds 0 1 2]``

1. ``train``: ``+experiment=rg_signal`` (``conf/experiment/rg_signal.yaml``: the settings of
   ``rg_congested`` on the paper's scenario) for each training seed, one run at a time into
   ``--runs/rg_signal_seed<k>`` with ``resume=auto`` (a finished run is skipped, a stopped one
   goes on).
2. ``evaluate``: every finished run's ``best.pt``, No-VSL, DVS-Rule and lane MTFC on the 24
   test seeds (``python -m dvs_rg.evaluate``, whose journal lets a stopped evaluation go on),
   paired against No-VSL: the runs pooled (each test seed's mean over the training seeds)
   and each run alone. Writes ``--out/summary.md`` and ``summary.json`` (commands, seeds,
   commit, wall times) beside the evaluation in ``--out/eval/``.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.congested import finished, run_times, train
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import interval, signed
from dvs_rg.evaluation.paired import paired_differences

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENT = "rg_signal"
SHOWN = ("tts_system", "trips", "tst", "tst_paper", "awt", "npc")


def read_rows(path: Path) -> list[dict]:
    """``episodes.csv`` as rows of floats (but the method and run names)."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return [{k: (v if k in ("method", "run") else float(v)) for k, v in r.items()} for r in rows]


def summarise(rows: list[dict]) -> dict:
    """The paired tables: the runs pooled per test seed, and each run alone."""
    for r in rows:
        r["seed"] = int(r["seed"])
    pooled = paired_differences(rows, COLUMNS)
    learned = [r for r in rows if r["run"].startswith(EXPERIMENT)]
    per_run = paired_differences(
        [*(r for r in rows if r["method"] == "no_vsl"), *({**r, "method": r["run"]} for r in learned)], COLUMNS
    )
    return {"pooled": pooled, "per_run": per_run}


def markdown(summary: dict, record: dict) -> str:
    def cell(e: dict, m: str) -> str:
        return f"{interval(e[f'{m}_diff'], e[f'{m}_lo'], e[f'{m}_hi'])} ({signed(e[f'{m}_diff_%'], 1)} %)"

    lines = ["# DVS-RG with the congested settings on the paper's merge (`rg_signal`)", "",
             f"Paired against No-VSL on {len(record['test_seeds'])} test seeds (95 % CI); "
             f"training seeds {record['seeds']}; `{record['command']}` at {record['commit'][:10]}.", ""]  # fmt: skip
    head = "| method | " + " | ".join(SHOWN) + " | seeds better (tts) |"
    for title, entries in (("Pooled over the training seeds", summary["pooled"]),
                           ("Each training seed", summary["per_run"])):  # fmt: skip
        lines += [f"## {title}", "", head, "|---|" + "---|" * (len(SHOWN) + 1)]
        for e in entries:
            lines.append(f"| {e['method']} | " + " | ".join(cell(e, m) for m in SHOWN)
                         + f" | {e['tts_system_better']}/{e['seeds']} |")  # fmt: skip
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.paper_merge", description=__doc__.split("\n\n")[0])
    parser.add_argument("--stage", choices=("all", "train", "evaluate"), default="all")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(STUDY_TEST))
    parser.add_argument("--runs", type=Path, default=ROOT / "runs/paper_merge")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/paper_merge")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every training run")
    args = parser.parse_args(argv)
    walls: dict = {}
    if args.stage in ("all", "train"):
        walls = train(args.runs, [EXPERIMENT], args.seeds, args.overrides)
    if args.stage == "train":
        return
    runs = [args.runs / f"{EXPERIMENT}_seed{s}" for s in args.seeds]
    done = [r for r in runs if finished(r)]
    if not done:
        sys.exit(f"error: no finished {EXPERIMENT} runs under {args.runs}: run the train stage first")
    started = time.perf_counter()
    command = [sys.executable, "-m", "dvs_rg.evaluate", *map(str, done), "--per-run", "--mtfc-lanes",
               "--jobs", str(args.jobs), "--out", str(args.out / "eval"), "--seeds", *map(str, args.test_seeds)]  # fmt: skip
    subprocess.run(command, check=True)
    rows = read_rows(args.out / "eval" / "episodes.csv")
    for r in rows:  # --per-run names each row's method by its run; pool the training seeds back
        r["method"] = EXPERIMENT if r["run"].startswith(EXPERIMENT) else r["method"]
    summary = summarise(rows)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    record = {"command": " ".join(["python -m benchmarks.paper_merge", *(argv if argv is not None else sys.argv[1:])]),
              "commit": commit, "date": time.strftime("%Y-%m-%d"), "seeds": [int(r.name.rsplit("seed", 1)[1]) for r in done],
              "test_seeds": args.test_seeds, "train_walls_s": walls, "train_minutes": run_times(args.runs),
              "evaluate_wall_s": round(time.perf_counter() - started, 1), **summary}  # fmt: skip
    atomic_write_text(args.out / "summary.json", json_text(record, indent=1))
    text = markdown(summary, record)
    atomic_write_text(args.out / "summary.md", text)
    provenance.write(args.out, command=record["command"].split(), seeds=args.test_seeds)
    print(text)


if __name__ == "__main__":
    main()
