"""The paper's Table II, rebuilt: ``make reproduce`` (``python -m benchmarks.reproduce``).

1. ``train``: every learned method (DVS-RG, DVS-PPO, DVS-TD3, DVS-DDPG, TD3LVSL) for seeds
   0, 1, 2 with its defaults, as one Hydra sweep into ``--runs`` with ``resume=auto``: a run
   that finished is skipped and one that stopped goes on, so the command can be re-run after
   a crash or in the next session. The runs sit in ``reproduction/training/`` and each one
   finished is archived (``python -m dvs_rg.archive``: its learner state dropped), so a
   session commits what it finished: ``python -m dvs_rg.archive
   benchmarks/results/reproduction/training && git add benchmarks/results/reproduction``.
2. ``evaluate``: the learning curves (``dvs_rg.report``), then every method (with No-VSL
   and DVS-Rule) on the 24 test demand seeds, paired against No-VSL (``dvs_rg.evaluate``).

The learned methods are the paper's (DVS-RG, DVS-PPO, DVS-TD3, DVS-DDPG, TD3LVSL) with
their defaults, and DVS-RG with issue 20's settings (``rg_signal``).

Writes ``--out`` (default ``benchmarks/results/reproduction/``): ``table.md``/``.csv``,
``episodes.csv``, ``boxplots.png``, ``timespace.png``, ``curves.png``, ``summary.md``,
``comparison.md`` (the paper's Table II beside ours: No-VSL in both units, then each
change against No-VSL with its paired CI, ``tst_paper`` for the paper's TST and
``tts_system`` and trips beside them), and
``reproduction.json`` with the commands, seeds, each run's exact config and the wall time
of each stage.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from benchmarks.common import load_record, run_command
from benchmarks.congested import run_times
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import signed
from dvs_rg.training.archive import archive_all

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ("rg", "ppo", "td3", "ddpg", "td3lvsl", "rg_signal")
SEEDS = (0, 1, 2)
#: The training runs: 18 of them take longer than a session here, so they are kept (and
#: committed) beside the results; each finished one is archived (``dvs_rg.archive``), and
#: a rerun skips it and resumes the one a session's end cut short.
RUNS = ROOT / "benchmarks/results/reproduction/training"


#: The paper's Table II (TST, AWT, BT, TTC = our NPC) and its printed changes against
#: No-VSL in percent, in the paper's row order. Its units differ from ours (its TST is a
#: count of stopped vehicles); the changes are what can be compared.
PAPER = {
    "no_vsl": ("No-VSL", (518.00, 8.86, 6133.50, 4574.00), None),
    "rule": ("DVS-Rule", (400.00, 4.16, 6028.50, 4377.00), (-22.78, -53.06, 0.05, -4.31)),
    "ddpg": ("DVS-DDPG", (375.00, 4.92, 6022.70, 4159.25), (-27.61, -44.43, 0.39, -9.07)),
    "td3lvsl": ("TD3LVSL", (378.38, 4.19, 6160.13, 4435.25), (-26.95, -52.72, 0.43, -3.03)),
    "td3": ("DVS-TD3", (332.75, 3.30, 6161.07, 4285.50), (-35.76, -62.76, 0.45, -6.31)),
    "ppo": ("DVS-PPO", (399.50, 5.44, 6151.01, 3959.66), (-22.88, -38.56, 0.29, -13.43)),
    "rg": ("DVS-RG", (308.67, 2.80, 6175.76, 3845.33), (-40.41, -68.44, 0.69, -15.93)),
}
#: The paper's four metrics and the reading of each here: its TST is ``tst_paper`` (stopped
#: vehicles summed over the decision instants), its TTC count is our NPC.
METRICS = (("tst", "tst_paper"), ("awt", "awt"), ("bt", "bt"), ("npc", "npc"))
#: Methods here that the paper's table lacks: DVS-RG with issue 20's settings.
EXTRA = {"rg_signal": "DVS-RG (issue-20 settings)"}


def comparison(folder: Path) -> str:
    """The paper's Table II beside ours (``folder/table.csv`` and ``paired.csv``): No-VSL in
    both units, then each method's change against No-VSL, the paper's / ours with the paired
    95 % CI over the test seeds, and ``tts_system`` and trips, which the paper lacks."""
    import csv

    means = {r["method"]: r for r in csv.DictReader((folder / "table.csv").open())}
    paired = {r["method"]: r for r in csv.DictReader((folder / "paired.csv").open())}
    base = means["no_vsl"]
    ours = [*METRICS, (None, "tts_system"), (None, "trips")]
    head = "| method | " + " | ".join(f"{(p or m).upper()} paper / here" if p else f"{m} here" for p, m in ours)
    lines = [head + " |", "|" + "---|" * (len(ours) + 1)]
    no_vsl = [f"{PAPER['no_vsl'][1][i]:g} / {float(base[m]):.1f}" for i, (_, m) in enumerate(METRICS)]
    lines.append(f"| No-VSL ({base['episodes']} seeds) | " + " | ".join(
        [*no_vsl, f"{float(base['tts_system']):.1f} veh·h", f"{float(base['trips']):.0f}"]) + " |")  # fmt: skip
    rows = [(k, label, change) for k, (label, _, change) in PAPER.items() if k != "no_vsl"]
    for key, (label, _, change) in [(k, (v, None, None)) for k, v in EXTRA.items()]:
        rows.append((key, label, change))
    for key, label, theirs in rows:
        row = paired.get(key)
        cells = []
        for i, (p, m) in enumerate(ours):
            mine = "-" if row is None else _change(row, m, float(base[m]))
            cells.append(mine if p is None else f"{'-' if theirs is None else f'{signed(theirs[i], 1)} %'} / {mine}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    if (folder / "episodes.csv").is_file():
        lines += ["", *per_run(folder, rows, base)]
    return "\n".join(lines) + "\n"


#: The columns of the per-run table: the paper's TST and AWT, and ``tts_system`` and trips.
RUN_METRICS = ("tst_paper", "awt", "tts_system", "trips")


def per_run(folder: Path, rows: list[tuple], base: dict) -> list[str]:
    """Every training seed of each learned method on its own, paired against No-VSL on the
    test seeds, then the method over its training seeds (each run's mean, Student-t CI)."""
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.evaluation.paired import across_runs, per_run_differences, read_episodes

    episodes = read_episodes(folder / "episodes.csv")
    runs = {e["method"]: e for e in per_run_differences(episodes, COLUMNS)}
    lines = [
        "Every training seed, paired against No-VSL on the test seeds (change in % of No-VSL's mean "
        "[95 % CI]); then the method over its training seeds (each run's mean, Student-t CI over the runs):",
        "",
        "| run | " + " | ".join(RUN_METRICS) + " |",
        "|" + "---|" * (len(RUN_METRICS) + 1),
    ]
    for key, label, _ in rows:
        mine = sorted(name for name in runs if name.rsplit("_seed", 1)[0] == key and "_seed" in name)
        for name in mine:
            cells = [_change(runs[name], m, float(base[m])) for m in RUN_METRICS]
            lines.append(f"| {label}, seed {name.rsplit('_seed', 1)[1]} | " + " | ".join(cells) + " |")
        if len(mine) > 1:
            over = {m: across_runs(episodes, key, "no_vsl", metric=m) for m in RUN_METRICS}
            cells = [_change({f"{m}_{k}": over[m][k] for k in ("diff", "lo", "hi")}, m, float(base[m]))
                     for m in RUN_METRICS]  # fmt: skip
            lines.append(f"| {label}, over {len(mine)} training seeds | " + " | ".join(cells) + " |")
    return lines


def _change(row: dict, metric: str, base: float) -> str:
    """A paired change in percent of No-VSL's mean, with its 95 % CI."""
    pct = [100.0 * float(row[f"{metric}_{k}"]) / base for k in ("diff", "lo", "hi")]
    return f"{signed(pct[0], 1)} % [{signed(pct[1], 1)}, {signed(pct[2], 1)}]"


def _commit() -> str:
    proc = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return proc.stdout.strip() or "unknown"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.reproduce", description=__doc__)
    parser.add_argument("--stage", choices=("all", "train", "evaluate"), default="all")
    parser.add_argument("--runs", type=Path, default=RUNS,
                        help="the run folders (default: committed beside the results, archived once finished)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/reproduction")
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS), choices=EXPERIMENTS)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(STUDY_TEST),
                        help="held-out demand seeds of the evaluation (default: the 24 of every study)")
    parser.add_argument("--jobs", type=int, default=2, help="parallel evaluation processes")
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every training run")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    record_file = args.out / "reproduction.json"
    record = load_record(record_file)
    py = sys.executable
    if args.stage in ("all", "train"):
        train = [py, "-m", "dvs_rg.train", "-m", "seed=" + ",".join(map(str, args.seeds)),
                 "+experiment=" + ",".join(args.experiments), "resume=auto",
                 f"hydra.sweep.dir={args.runs}", "logger.progress=false", *args.overrides]  # fmt: skip
        record["wall_s"]["train"] = run_command(train)
        record["train_command"] = " ".join(train[1:])
        for run, what in archive_all([args.runs]).items():  # small enough to commit
            print(f"{run}: {what}")
    if args.stage in ("all", "evaluate"):
        report = [py, "-m", "dvs_rg.report", str(args.runs), "--out", str(args.out)]
        evaluate = [py, "-m", "dvs_rg.evaluate", str(args.runs), "--out", str(args.out),
                    "--jobs", str(args.jobs), "--seeds", *map(str, args.test_seeds)]  # fmt: skip
        record["wall_s"]["report"] = run_command(report)
        record["wall_s"]["evaluate"] = run_command(evaluate)
        record["evaluate_command"] = " ".join(evaluate[1:])
        text = comparison(args.out)
        atomic_write_text(args.out / "comparison.md", text)
        print(text)
    record.update(
        {
            "commit": _commit(),
            "experiments": args.experiments,
            "training_seeds": args.seeds,
            "test_demand_seeds": args.test_seeds,
            "training_minutes": run_times(args.runs),  # collection + updates of each finished run
            "runs": {
                p.parent.name: json.loads(p.read_text())
                for p in sorted(Path(args.runs).glob("*/config.json"))
            },
        }
    )
    record["wall_s"]["total"] = sum(v for k, v in record["wall_s"].items() if k != "total")
    atomic_write_text(record_file, json_text(record, indent=1, default=str))
    evaluation = args.out / "evaluation.json"  # the test seeds of its evaluate stage
    seeds = json.loads(evaluation.read_text())["seeds"] if evaluation.is_file() else ()
    provenance.write(args.out, seeds=seeds, training_seeds=args.seeds)
    print(f"written: {args.out} (total {record['wall_s']['total'] / 60:.1f} min)")


if __name__ == "__main__":
    main()
