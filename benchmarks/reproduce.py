"""The paper's Table II, rebuilt: ``make reproduce`` (``python -m benchmarks.reproduce``).

1. ``train``: every learned method (DVS-RG, DVS-PPO, DVS-TD3, DVS-DDPG, TD3LVSL) for seeds
   0, 1, 2 with its defaults, as one Hydra sweep into ``--runs`` with ``resume=auto``: a run
   that finished is skipped and one that stopped goes on, so the command can be re-run after
   a crash.
2. ``evaluate``: the learning curves (``dvs_rg.report``), then all seven methods (with
   No-VSL and DVS-Rule) on the 8 test demand seeds (``dvs_rg.evaluate``).

Writes ``--out`` (default ``benchmarks/results/reproduction/``): ``table.md``/``.csv``,
``episodes.csv``, ``boxplots.png``, ``timespace.png``, ``curves.png``, ``summary.md``,
``comparison.md`` (the changes against No-VSL beside the paper's Table II), and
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
from dvs_rg import provenance
from dvs_rg.evaluate import TEST_SEEDS
from dvs_rg.files import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ("rg", "ppo", "td3", "ddpg", "td3lvsl")
SEEDS = (0, 1, 2)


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
METRICS = ("tst", "awt", "bt", "npc")


def comparison(table_csv: Path) -> str:
    """The reproduced changes against No-VSL beside the paper's, one row per method."""
    import csv

    rows = {r["method"]: r for r in csv.DictReader(table_csv.open())}
    head = "| method | " + " | ".join(f"{m.upper()} paper / here" for m in METRICS) + " | return here |"
    lines = [head, "|" + "---|" * (len(METRICS) + 2)]
    for key, (label, _, paper) in PAPER.items():
        row = rows.get(key)
        cells = []
        for i, m in enumerate(METRICS):
            theirs = "0 (base)" if paper is None else f"{paper[i]:+.2f} %"
            change = row.get(f"{m}_change_%") if row else None
            ours = "-" if row is None else ("0 (base)" if key == "no_vsl" else f"{float(change):+.2f} %")
            cells.append(f"{theirs} / {ours}")
        ret = "-" if row is None else f"{float(row['return']):.2f} ± {float(row['return_std']):.2f}"
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {ret} |")
    return "\n".join(lines) + "\n"


def _commit() -> str:
    proc = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return proc.stdout.strip() or "unknown"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.reproduce", description=__doc__)
    parser.add_argument("--stage", choices=("all", "train", "evaluate"), default="all")
    parser.add_argument("--runs", type=Path, default=Path("runs/reproduction"))
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/reproduction")
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS), choices=EXPERIMENTS)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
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
    if args.stage in ("all", "evaluate"):
        report = [py, "-m", "dvs_rg.report", str(args.runs), "--out", str(args.out)]
        evaluate = [py, "-m", "dvs_rg.evaluate", str(args.runs), "--out", str(args.out),
                    "--jobs", str(args.jobs)]  # fmt: skip
        record["wall_s"]["report"] = run_command(report)
        record["wall_s"]["evaluate"] = run_command(evaluate)
        record["evaluate_command"] = " ".join(evaluate[1:])
        text = comparison(args.out / "table.csv")
        atomic_write_text(args.out / "comparison.md", text)
        print(text)
    record.update(
        {
            "commit": _commit(),
            "experiments": args.experiments,
            "training_seeds": args.seeds,
            "test_demand_seeds": list(TEST_SEEDS),
            "runs": {
                p.parent.name: json.loads(p.read_text())
                for p in sorted(Path(args.runs).glob("*/config.json"))
            },
        }
    )
    record["wall_s"]["total"] = sum(v for k, v in record["wall_s"].items() if k != "total")
    atomic_write_text(record_file, json.dumps(record, indent=1, default=str))
    evaluation = args.out / "evaluation.json"  # the test seeds of its evaluate stage
    seeds = json.loads(evaluation.read_text())["seeds"] if evaluation.is_file() else ()
    provenance.write(args.out, seeds=seeds, training_seeds=args.seeds)
    print(f"written: {args.out} (total {record['wall_s']['total'] / 60:.1f} min)")


if __name__ == "__main__":
    main()
