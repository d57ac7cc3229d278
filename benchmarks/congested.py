"""DVS-RG where control matters: ``make congested`` (``python -m benchmarks.congested``).

The congested preset is ``lanedrop_eidm``, the headroom study's pick (lane MTFC gains
−6.2 % ``tts_system`` there, ``benchmarks/results/headroom/``).

1. ``train``: DVS-RG, DVS-PPO and DVS-TD3 (``+experiment={rg,ppo,td3}_congested``) for
   each training seed, one run at a time into ``--runs/<experiment>_seed<k>`` with
   ``resume=auto``: a finished run is skipped, a stopped one goes on. Seeds come first in
   the order, so a study cut short has every method on its first seeds.
2. ``evaluate``: every run's ``best.pt`` (picked on the validation seeds), No-VSL, DVS-Rule,
   lane MTFC and the open-loop plan fitted on the validation seeds, on the 24 test seeds,
   paired against No-VSL (``--out/eval/paired.csv``); the graph's value, DVS-RG − DVS-PPO
   paired per seed; the learning curves (``dvs_rg.report``).
3. ``policies``: each run's selected policy copied to ``policies/lanedrop_eidm/<method>_seed<k>.pt``.

``--out/congested.json`` records the commands, seeds, configs, wall times and the targets.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from benchmarks.common import load_record, run_command
from dvs_rg.files import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "lanedrop_eidm"
EXPERIMENTS = ("rg_congested", "ppo_congested", "td3_congested")
SEEDS = (0, 1, 2)
TEST_SEEDS = tuple(range(20001, 20025))
#: The open-loop plan that the headroom study fitted on the validation seeds (its rows.json):
#: every lane at v_max, i.e. no control.
HEADROOM_ROWS = ROOT / "benchmarks/results/headroom" / SCENARIO / "rows.json"


def fitted_plan() -> list[float]:
    """The fixed plan of the headroom study's efficiency search on this preset."""
    if not HEADROOM_ROWS.exists():
        sys.exit(f"error: {HEADROOM_ROWS} is missing: run `make headroom` first (it fits the open-loop plan)")
    for row in json.loads(HEADROOM_ROWS.read_text()):
        if row["kind"] == "fixed" and row["objective"] == "efficiency":
            return [float(v) for v in row["plan"][0]]
    sys.exit(f"error: {HEADROOM_ROWS} has no fixed efficiency plan: run `make headroom` first")


def train(runs: Path, experiments: list[str], seeds: list[int], overrides: list[str]) -> dict[str, float]:
    """Each run in turn, seed-major; returns each run's wall seconds in this invocation."""
    walls = {}
    for seed in seeds:
        for exp in experiments:
            folder = runs / f"{exp}_seed{seed}"
            command = [sys.executable, "-m", "dvs_rg.train", f"+experiment={exp}", f"seed={seed}",
                       "resume=auto", f"hydra.run.dir={folder}", "logger.progress=false", *overrides]  # fmt: skip
            walls[folder.name] = run_command(command)
    return walls


def ship_policies(runs: Path, dest: Path) -> list[str]:
    """Each finished run's selected ``policy.pt`` as ``dest/<method>_seed<k>.pt``."""
    dest.mkdir(parents=True, exist_ok=True)
    shipped = []
    for policy in sorted(runs.glob("*_seed*/policy.pt")):
        name = policy.parent.name.replace("_congested", "")
        shutil.copyfile(policy, dest / f"{name}.pt")
        shipped.append(str(dest / f"{name}.pt"))
    return shipped


def run_times(runs: Path) -> dict[str, float]:
    """Training minutes of each run, from its history (collection + updates; the
    validation episodes come on top)."""
    out = {}
    for history in sorted(runs.glob("*_seed*/history.json")):
        records = [r for r in json.loads(history.read_text()) if "timing" in r]
        out[history.parent.name] = (
            sum(r["timing"]["collect_s"] + r["timing"]["update_s"] for r in records) / 60
        )
    return out


def _entry(entries: list[dict], method: str) -> dict | None:
    return next((e for e in entries if e["method"] == method), None)


def _cell(e: dict | None, m: str) -> str:
    if e is None:
        return "-"
    return f"{e[f'{m}_diff']:+.2f} [{e[f'{m}_lo']:+.2f}, {e[f'{m}_hi']:+.2f}] ({e[f'{m}_diff_%']:+.1f} %)"


def write_targets(folder: Path, plan: list[float]) -> dict:
    """From ``folder/episodes.csv``: the paired table per training run, the graph's value
    (DVS-RG − DVS-PPO per test seed) and whether each target of the issue holds."""
    from dvs_rg.evaluate import COLUMNS, _csv
    from dvs_rg.paired import paired_differences, paired_markdown, read_episodes

    rows = read_episodes(folder / "episodes.csv")
    entries = paired_differences(rows, COLUMNS)
    per_run = paired_differences([{**r, "method": r["run"]} for r in rows], COLUMNS)
    atomic_write_text(folder / "paired_per_run.csv", _csv(per_run))
    atomic_write_text(folder / "paired_per_run.md", paired_markdown(per_run, COLUMNS))
    pair = [r for r in rows if r["method"] in ("rg_congested", "ppo_congested")]
    graph = paired_differences(pair, COLUMNS, baseline="ppo_congested")
    atomic_write_text(folder / "graph_value.csv", _csv(graph))
    atomic_write_text(folder / "graph_value.md", paired_markdown(graph, COLUMNS, baseline="ppo_congested"))
    rg = _entry(entries, "rg_congested")
    plan_name = "fixed[" + ",".join(f"{v:g}" for v in plan) + "]"
    plan_e, mtfc = _entry(entries, plan_name), _entry(entries, "mtfc_lanes")
    trips_base = sum(r["trips"] for r in rows if r["method"] == "no_vsl") / max(
        1, sum(r["method"] == "no_vsl" for r in rows)
    )
    targets: dict = {}
    if rg is not None:
        plan_gain = -plan_e["tts_system_diff"] if plan_e else 0.0
        rg_gain = -rg["tts_system_diff"]
        targets = {
            "tts_system CI below 0": rg["tts_system_hi"] < 0,
            "trips CI lower bound >= -1 % of No-VSL": rg["trips_lo"] >= -0.01 * trips_base,
            "captures >= 50 % of the fitted open-loop plan's gain": rg_gain >= 0.5 * plan_gain,
            "open-loop plan gain (veh·h)": plan_gain,
            "DVS-RG gain (veh·h)": rg_gain,
            "share of lane MTFC's gain": rg_gain / -mtfc["tts_system_diff"] if mtfc else None,
        }
    lines = ["| method − No-VSL | tts_system (veh·h) | trips | NPC |", "|---|---|---|---|"]
    for e in entries:
        lines.append(
            f"| {e['method']} | {_cell(e, 'tts_system')} | {_cell(e, 'trips')} | {_cell(e, 'npc')} |"
        )
    g = _entry(graph, "rg_congested")
    lines += ["", f"Graph's value, DVS-RG − DVS-PPO per test seed: tts_system {_cell(g, 'tts_system')}, "
              f"trips {_cell(g, 'trips')}, NPC {_cell(g, 'npc')}", "", "| target | holds |", "|---|---|"]  # fmt: skip
    lines += [
        f"| {k} | {v if isinstance(v, bool) else ('-' if v is None else f'{v:.3g}')} |"
        for k, v in targets.items()
    ]
    atomic_write_text(folder / "targets.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return targets


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.congested", description=__doc__)
    parser.add_argument("--stage", choices=("all", "train", "evaluate"), default="all")
    parser.add_argument("--runs", type=Path, default=Path("runs/congested"))
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/congested")
    parser.add_argument("--policies", type=Path, default=ROOT / "policies" / SCENARIO)
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS), choices=EXPERIMENTS)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(TEST_SEEDS))
    parser.add_argument("--jobs", type=int, default=2, help="parallel evaluation processes")
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every training run")
    args = parser.parse_args(argv)
    for seed in args.seeds:
        if seed < 0:
            parser.error(f"--seeds {seed} is not allowed: training seeds are whole numbers >= 0")
    plan = fitted_plan()
    args.out.mkdir(parents=True, exist_ok=True)
    record_file = args.out / "congested.json"
    record = load_record(record_file)
    py = sys.executable
    if args.stage in ("all", "train"):
        for name, wall in train(args.runs, args.experiments, args.seeds, args.overrides).items():
            record["wall_s"][name] = record["wall_s"].get(name, 0.0) + wall
    if args.stage in ("all", "evaluate"):
        if not list(args.runs.glob("*_seed*/checkpoint.pt")):
            sys.exit(f"error: no trained runs under {args.runs}: run the train stage first")
        evaluate = [py, "-m", "dvs_rg.evaluate", str(args.runs), "--out", str(args.out / "eval"),
                    "--jobs", str(args.jobs), "--mtfc-lanes", "--fixed", ",".join(f"{v:g}" for v in plan),
                    "--seeds", *map(str, args.test_seeds)]  # fmt: skip
        record["wall_s"]["report"] = run_command([py, "-m", "dvs_rg.report", str(args.runs), "--out", str(args.out),
                                           "--metric", "tts_system"])  # fmt: skip
        record["wall_s"]["evaluate"] = run_command(evaluate)
        record["evaluate_command"] = " ".join(evaluate[1:])
        record["targets"] = write_targets(args.out / "eval", plan)
        record["policies"] = ship_policies(args.runs, args.policies)
    record.update(
        {
            "scenario": SCENARIO,
            "experiments": args.experiments,
            "training_seeds": args.seeds,
            "test_demand_seeds": args.test_seeds,
            "fitted_open_loop_plan": plan,
            "training_minutes": run_times(args.runs),
            "runs": {
                p.parent.name: json.loads(p.read_text()) for p in sorted(args.runs.glob("*/config.json"))
            },
        }
    )
    atomic_write_text(record_file, json.dumps(record, indent=1, default=str))
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
