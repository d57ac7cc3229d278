"""Teleporting, measured: the headline tables under SUMO's default ``time_to_teleport`` (300 s).

``python -m benchmarks.teleport [--stage all|evaluate|compare] [--jobs 2]`` (``make teleport``)

The project runs SUMO with teleporting off (``time_to_teleport: -1``, docs/METRICS.md
"Jams and teleporting"). This study evaluates the same methods on the same 24 test seeds
with SUMO's default instead (``dvs_rg.evaluate --time-to-teleport 300``), on the first 12
of the 24 test seeds (``--seeds`` for others):

- the paper's Table II: the DVS-RG and TD3LVSL runs of ``make reproduce`` (seeds 0-2),
  No-VSL and DVS-Rule, into ``OUT/reproduction``;
- the congested preset: the shipped DVS-RG policies, No-VSL, DVS-Rule and the best constant
  plan, into ``OUT/congested``.

``compare`` pairs each of those rows with the committed one made with teleporting off
(``reproduction/episodes.csv``, ``congested/eval/episodes.csv``), per method:
``tts_system`` at −1 and at 300, their paired difference with its 95 % CI, the jammed
episodes under each and the mean number of teleports (``OUT/comparison.md``). Each
evaluation keeps its finished episodes in its journal, so a stopped study goes on.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from benchmarks.congested import fitted_plan
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text
from dvs_rg.core.numbers import interval
from dvs_rg.evaluation.paired import ci_half_width, read_episodes

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks/results"
TELEPORT = 300
#: The first 12 of the 24 test seeds: the study's 336 episodes on 24 did not fit the session
#: that made it beside the regeneration of every learned table (about 14 min here on 12).
SEEDS = STUDY_TEST[:12]
#: Each table: its committed folder (teleporting off) and what the evaluate command reads.
#: DVS-RG (the paper's method) and TD3LVSL (which holds traffic at the entrance, where
#: vehicles wait longest) of Table II; the shipped DVS-RG policies of the congested preset.
TABLES = {
    "reproduction": (RESULTS / "reproduction", [f"benchmarks/results/reproduction/training/{m}_seed{k}"
                                                for m in ("rg", "td3lvsl") for k in range(3)]),
    "congested": (RESULTS / "congested/eval", ["--policy", *(f"policies/lanedrop_eidm/rg_seed{k}.pt" for k in range(3))]),
}  # fmt: skip


def evaluate(out: Path, jobs: int, seeds: list[int]) -> None:
    for name, (_, inputs) in TABLES.items():
        extra = ["--fixed", ",".join(f"{v:g}" for v in fitted_plan())] if name == "congested" else []
        command = [sys.executable, "-m", "dvs_rg.evaluate", *inputs, *extra, "--out", str(out / name),
                   "--jobs", str(jobs), "--time-to-teleport", str(TELEPORT), "--seeds", *map(str, seeds)]  # fmt: skip
        print("+", " ".join(command[1:]), flush=True)
        subprocess.run(command, check=True, cwd=ROOT)


def compare(out: Path) -> str:
    """``OUT/comparison.md``: per table and method, teleporting off against 300 s."""
    lines = [
        f"Teleporting off (`time_to_teleport: -1`, the committed tables) against SUMO's default ({TELEPORT} s), "
        "on the same test seeds, paired per seed (`python -m benchmarks.teleport`).",
        "",
        f"| table | method | episodes | tts_system at −1 (veh·h) | at {TELEPORT} s | {TELEPORT} s − (−1) [95 % CI] "
        f"| jammed at −1 / at {TELEPORT} s | teleports a episode at {TELEPORT} s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, (committed, _) in TABLES.items():
        if not (out / name / "episodes.csv").is_file():
            continue
        off = {(r["run"], r["seed"]): r for r in read_episodes(committed / "episodes.csv")}
        on = read_episodes(out / name / "episodes.csv")
        by_method: dict[str, list[tuple[dict, dict]]] = defaultdict(list)
        for r in on:
            if (r["run"], r["seed"]) in off:
                by_method[r["method"]].append((off[(r["run"], r["seed"])], r))
        for method, pairs in by_method.items():
            a = np.array([p[0]["tts_system"] for p in pairs])
            b = np.array([p[1]["tts_system"] for p in pairs])
            diff = b - a
            half = ci_half_width(diff) if len(diff) > 1 else float("nan")
            jam_off = int(sum(p[0].get("jammed", 0) for p in pairs))
            jam_on = int(sum(p[1].get("jammed", 0) for p in pairs))
            teleports = float(np.mean([p[1].get("teleports", 0.0) for p in pairs]))
            lines.append(f"| {name} | {method} | {len(pairs)} | {a.mean():.2f} | {b.mean():.2f} | "
                         f"{interval(diff.mean(), diff.mean() - half, diff.mean() + half)} | "
                         f"{jam_off} / {jam_on} | {teleports:.1f} |")  # fmt: skip
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "comparison.md", text)
    return text


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.teleport", description=__doc__.split("\n\n")[0])
    parser.add_argument("--stage", choices=("all", "evaluate", "compare"), default="all")
    parser.add_argument("--out", type=Path, default=RESULTS / "teleport")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS),
                        help="test demand seeds (default: the first 12 of the 24, as committed)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs={args.jobs} is not allowed: a number >= 1")
    if args.stage in ("all", "evaluate"):
        evaluate(args.out, args.jobs, args.seeds)
    if args.stage in ("all", "compare"):
        print(compare(args.out))
        provenance.write(args.out, seeds=args.seeds, time_to_teleport=TELEPORT)


if __name__ == "__main__":
    main()
