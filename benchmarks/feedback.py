"""DVS-RG where reading the traffic pays: ``make feedback`` (``python -m benchmarks.feedback``).

On ``lanedrop_eidm_peak_wide`` (a peak that starts anywhere 10-100 min into a 3-hour window)
the feedback study (``make state-dependent-peak-wide``) found that a switch on the measured
occupancy beats the best constant plan by 6.3 % and the best time-of-day plan by 2.8 %. This
benchmark asks whether the learners find that too:

1. ``train``: each experiment (``rg_feedback``: DVS-RG; ``ppo_feedback``: DVS-PPO, the flat
   state with every other setting the same; ``td3_feedback``: DVS-TD3) for each training seed, one run at a time into
   ``--runs/<experiment>_seed<k>`` with ``resume=auto`` (:func:`benchmarks.congested.train`).
2. ``evaluate``: every finished run's ``best.pt`` on the 24 test seeds (``dvs_rg.evaluate``),
   paired per seed with the feedback study's committed rows of the same episodes: No-VSL, the
   best constant plan, the time-of-day plan, the switch, the oracle and lane MTFC
   (``benchmarks/results/state_dependent/PRESET/summary.json``; its No-VSL rows must equal
   this evaluation's, or the two are not the same episodes). Per run and as the mean over
   training seeds: learner − constant, − clock, − switch, − No-VSL; the graph's value
   (DVS-RG − DVS-PPO) per test seed and over training seeds.
3. ``state value``: ``python -m dvs_rg.state_value`` of each run (``RUN/state_value.json``):
   the policy minus its constant projection, and how far its limits move within an episode;
   for a PPO run also the policy sampled with its training noise minus the policy (what
   training optimised against what is evaluated).
4. **Time to solution** per run: the episodes and minutes until its validation score first
   matched the best constant plan's on the same validation seeds; and until it first beat
   its own start by the selection's paired margin (for a run around a base controller, the
   start is the controller).

Writes ``--out/summary.json``, ``table.md``, ``eval/`` and ``provenance.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from benchmarks.common import add_wall, load_record, other_no_vsl_seeds, run_command, state_values
from benchmarks.congested import finished, method_entry, run_times, ship_policies, train
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import MISSING, interval, signed

ROOT = Path(__file__).resolve().parents[1]
PRESET = "lanedrop_eidm_peak_wide"
EXPERIMENTS = ("rg_feedback", "ppo_feedback", "td3_feedback")
SEEDS = (0, 1, 2)
#: The feedback study's references, paired with each learner.
REFERENCES = ("no_vsl", "constant", "clock", "switch", "oracle", "mtfc_lanes")
SHOWN = ("tts_system", "trips", "tst", "awt")


def study_rows(preset: str = PRESET) -> tuple[list[dict], dict]:
    """The feedback study's test rows (one per reference and seed) and its record."""
    record = json.loads((ROOT / "benchmarks/results/state_dependent" / preset / "summary.json").read_text())
    return [{**r, "run": r["method"]} for r in record["rows"] if r["method"] in REFERENCES], record


def joined(learned: list[dict], references: list[dict]) -> list[dict]:
    """The evaluation's learner rows beside the study's references, after checking that both
    ran the same No-VSL episodes (equal ``tts_system`` per seed)."""
    if other_no_vsl_seeds(learned, references):
        raise SystemExit("error: this evaluation's No-VSL episodes differ from the feedback study's: "
                         "not the same scenario, seeds or simulation, so the two cannot be paired")  # fmt: skip
    learners = [r for r in learned if r["method"] not in REFERENCES]
    return learners + references


def compare(rows: list[dict], experiments: list[str]) -> dict:
    """Paired tables: each learner (mean over its runs, and each run) against each reference,
    and the graph's value."""
    from dvs_rg.evaluation.paired import across_runs, paired_differences

    out: dict = {"mean_over_runs": {}, "per_run": {}, "over_training_seeds": {}}
    for baseline in REFERENCES:
        pair = [r for r in rows if r["method"] in (*experiments, baseline)]
        out["mean_over_runs"][baseline] = paired_differences(pair, SHOWN, baseline=baseline)
        per_run = [{**r, "method": r["run"]} for r in pair]
        out["per_run"][baseline] = paired_differences(per_run, SHOWN, baseline=baseline)
        out["over_training_seeds"][baseline] = {e: across_runs(rows, e, baseline) for e in experiments}
    if {"rg_feedback", "ppo_feedback"} <= set(experiments):
        pair = [r for r in rows if r["method"] in ("rg_feedback", "ppo_feedback")]
        out["graph_value"] = paired_differences(pair, SHOWN, baseline="ppo_feedback")
        out["graph_value_over_training_seeds"] = across_runs(rows, "rg_feedback", "ppo_feedback")
    return out


def time_to_solution(run: Path, constant_validation: float) -> dict | None:
    """The first validation of ``run`` whose ``tts_system`` is at most the best constant
    plan's on the same seeds: its iteration, episodes and wall minutes (None: none did)."""
    return _first(run, lambda r: r["eval"]["tts_system"] <= constant_validation,
                  {"constant_validation_tts_system": constant_validation})  # fmt: skip


def time_to_beat_start(run: Path) -> dict | None:
    """The first validation after the start that the run selected (it beat the best so far
    by the paired margin, the start included): when learning first added to where it began
    (a run around a base controller starts as that controller). None: it never did."""
    return _first(run, lambda r: r["iteration"] > 0 and r.get("selected", False), {})


def _first(run: Path, found, extra: dict) -> dict | None:
    history = json.loads((run / "history.json").read_text())
    config = json.loads((run / "config.json").read_text())
    per_iteration = config["algo"]["episodes_per_iteration"] * config["env"]["num_workers"]
    wall = 0.0
    for r in history:
        t = r.get("timing", {})
        wall += t.get("collect_s", 0.0) + t.get("update_s", 0.0) + t.get("validation_s", 0.0)
        if "eval" in r and found(r):
            return {"iteration": r["iteration"], "episodes": r["iteration"] * per_iteration,
                    "wall_min": round(wall / 60, 1), "validation_tts_system": r["eval"]["tts_system"], **extra}  # fmt: skip
    return None


def constant_on_validation(record: dict, seeds: list[int], jobs: int) -> float:
    """The best constant plan's mean ``tts_system`` on the runs' validation ``seeds`` (through
    the headroom cache: its episodes run once)."""
    from benchmarks.state_dependent import sumo_runner

    run, _, _, _, episodes = sumo_runner(record["preset"], jobs, ROOT / "benchmarks/results/headroom")
    try:
        rows = run(tuple(record["constant"]["plan"]), seeds)
    finally:
        episodes.close()
    return sum(r["tts_system"] for r in rows) / len(rows)


def _cell(e: dict | None) -> str:
    if not e:
        return "-"
    return (f"{interval(e['tts_system_diff'], e['tts_system_lo'], e['tts_system_hi'])} "
            f"({signed(e['tts_system_diff_%'], 1)} %, {e['tts_system_better']}/{e['seeds']})")  # fmt: skip


def _when(t: dict | None) -> str:
    return "not within the budget" if t is None else f"{t['episodes']} episodes, {t['wall_min']} min"


def _gap(g: dict | None, metric: str = "tts_system") -> str:
    return "-" if not g else f"{interval(g[metric + '_diff'], g[metric + '_lo'], g[metric + '_hi'])}"


def _over(a: dict | None) -> str:
    """An ``across_runs`` cell: the mean over training seeds and its CI (none for one run)."""
    if not a:
        return "-"
    lo = signed(a["lo"])  # none for one run
    ci = "" if lo == MISSING else f" [{lo}, {signed(a['hi'])}]"
    return f"{signed(a['diff'])}{ci}"


def markdown(summary: dict) -> str:
    """The table: each learner and run against each reference, in veh·h of ``tts_system``."""
    cmp = summary["comparison"]
    head = "| learner − reference | " + " | ".join(REFERENCES) + " |"
    lines = [head, "|" + "---|" * (len(REFERENCES) + 1)]
    names = [e["method"] for e in cmp["mean_over_runs"]["constant"]]
    names += [e["method"] for e in cmp["per_run"]["constant"] if e["method"] not in names]
    entry = {(name, ref): method_entry(cmp["mean_over_runs"][ref] + cmp["per_run"][ref], name)
             for name in names for ref in REFERENCES}  # fmt: skip
    for name in names:
        lines.append(f"| {name} | " + " | ".join(_cell(entry[name, ref]) for ref in REFERENCES) + " |")
    for metric, unit in (("tst", "veh·s"), ("awt", "s")):  # beside tts_system: holding traffic outside games them
        lines += ["", f"| learner − reference: {metric} ({unit}) | " + " | ".join(REFERENCES) + " |",
                  "|" + "---|" * (len(REFERENCES) + 1)]  # fmt: skip
        for name in names:
            lines.append(f"| {name} | " + " | ".join(_gap(entry[name, ref], metric) for ref in REFERENCES) + " |")
    over = cmp.get("over_training_seeds", {})
    lines += ["", "| over training seeds: each run's mean − reference (veh·h) | " + " | ".join(REFERENCES) + " |",
              "|" + "---|" * (len(REFERENCES) + 1)]  # fmt: skip
    for e in cmp["mean_over_runs"]["constant"]:
        a = [over.get(ref, {}).get(e["method"]) for ref in REFERENCES]
        lines.append(f"| {e['method']} (runs: {len((a[0] or {}).get('training_seeds', []))}) | "
                     + " | ".join(_over(x) for x in a) + " |")  # fmt: skip
    if "graph_value" in cmp:
        g = next(iter(cmp["graph_value"]), None)
        a = cmp["graph_value_over_training_seeds"]
        lines += ["", f"Graph's value, DVS-RG − DVS-PPO per test seed: tts_system {_cell(g)}",
                  "Over training seeds: " + _over(a)]  # fmt: skip
    lines += ["", "| run | state's value: policy − projection (veh·h) | limit std within an episode (m/s) | "
              "sampled with its training noise − policy (veh·h) | time to solution | first beat its start |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for name, sv in summary["state_value"].items():
        value, noisy = (_gap(sv.get(k)) for k in ("policy_minus_projection", "sampled_minus_policy"))
        std = ", ".join(f"{v:.2f}" for v in sv["limit_std_within_episode"])
        when = [_when(summary[k].get(name)) if k in summary else "-" for k in ("time_to_solution", "time_to_beat_start")]
        lines.append(f"| {name} | {value} | {std} | {noisy} | {when[0]} | {when[1]} |")
    return "\n".join(lines) + "\n"


def retable(out: Path) -> None:
    """``summary.json``'s comparison and ``table.md`` again from ``out``'s evaluated episodes."""
    from dvs_rg.evaluation.paired import read_episodes

    summary = json.loads((out / "summary.json").read_text())
    rows = joined(read_episodes(out / "eval" / "episodes.csv"), study_rows()[0])
    summary["comparison"] = compare(rows, summary["experiments"])
    atomic_write_text(out / "summary.json", json_text(summary, indent=1))
    atomic_write_text(out / "table.md", markdown(summary))
    provenance.amend(out)
    print(markdown(summary))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.feedback", description=__doc__.split("\n\n")[0])
    parser.add_argument("--stage", choices=("all", "train", "evaluate", "table"), default="all",
                        help="table: the comparison and table again from the committed OUT/eval/episodes.csv "
                             "and OUT/summary.json, running no episode")  # fmt: skip
    parser.add_argument("--runs", type=Path, default=Path("runs/feedback"))
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/feedback")
    parser.add_argument("--policies", type=Path, default=ROOT / "policies" / PRESET)
    parser.add_argument("--no-ship", action="store_true",
                        help="copy no policy to --policies (for runs whose limits do not move within an episode)")
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(STUDY_TEST))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--keep-episodes", action="store_true",
                        help="keep the evaluation's episodes (OUT/eval/episodes.partial.jsonl, not committed) "
                             "so that a later evaluation with more runs runs only the new ones")  # fmt: skip
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every training run")
    args = parser.parse_args(argv)
    for seed in args.seeds:
        if seed < 0:
            parser.error(f"--seeds {seed} is not allowed: training seeds are whole numbers >= 0")
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs} is not allowed: a number >= 1")
    args.out.mkdir(parents=True, exist_ok=True)
    record = load_record(args.out / "feedback.json")
    if args.stage == "table":
        return retable(args.out)
    if args.stage in ("all", "train"):
        for name, wall in train(args.runs, args.experiments, args.seeds, args.overrides).items():
            add_wall(record["wall_s"], name, wall)
    if args.stage in ("all", "evaluate"):
        runs = [args.runs / f"{e}_seed{s}" for s in args.seeds for e in args.experiments]
        runs = [r for r in runs if finished(r)]
        if not runs:
            sys.exit(f"error: no finished runs of {args.experiments} under {args.runs}: run the train stage first")
        py = sys.executable
        evaluate = [py, "-m", "dvs_rg.evaluate", *map(str, runs), "--out", str(args.out / "eval"),
                    "--jobs", str(args.jobs), "--seeds", *map(str, args.test_seeds)]  # fmt: skip
        if args.keep_episodes:
            evaluate.append("--keep-episodes")
        add_wall(record["wall_s"], "evaluate", run_command(evaluate))
        from dvs_rg.evaluation.paired import read_episodes

        references, study = study_rows()
        rows = joined(read_episodes(args.out / "eval" / "episodes.csv"), references)
        journal = args.out / "eval" / "episodes.partial.jsonl" if args.keep_episodes else None
        state = state_values(runs, args.jobs, args.test_seeds, journal, record["wall_s"])
        validation = json.loads((runs[0] / "config.json").read_text())["env"]["eval_demand_seeds"]
        bar = constant_on_validation(study, validation, args.jobs)
        summary = {
            "preset": PRESET, "experiments": args.experiments, "training_seeds": args.seeds,
            "test_seeds": args.test_seeds, "runs": [r.name for r in runs],
            "constant_plan": study["constant"]["plan"], "comparison": compare(rows, args.experiments),
            "state_value": state, "constant_validation_tts_system": bar,
            "time_to_solution": {r.name: time_to_solution(r, bar) for r in runs},
            "time_to_beat_start": {r.name: time_to_beat_start(r) for r in runs},
            "training_minutes": run_times(args.runs),
            "policies": [] if args.no_ship else ship_policies(runs, args.policies),
        }  # fmt: skip
        atomic_write_text(args.out / "summary.json", json_text(summary, indent=1))
        text = markdown(summary)
        atomic_write_text(args.out / "table.md", text)
        print(text)
    atomic_write_text(args.out / "feedback.json", json_text(record, indent=1, default=str))
    if args.stage in ("all", "evaluate"):  # after every file it covers
        provenance.write(args.out, seeds=args.test_seeds, training_seeds=args.seeds)
    else:  # the training's wall seconds in feedback.json
        provenance.amend(args.out)


if __name__ == "__main__":
    main()
