"""DVS-RG where control matters: ``make congested`` (``python -m benchmarks.congested``).

The congested preset is ``lanedrop_eidm``, the headroom study's pick (lane MTFC gains
−6.2 % ``tts_system`` there, ``benchmarks/results/headroom/``).

1. ``train``: DVS-RG, DVS-PPO and DVS-TD3 (``+experiment={rg,ppo,td3}_congested``) for
   each training seed, one run at a time into ``--runs/<experiment>_seed<k>`` with
   ``resume=auto``: a finished run is skipped, a stopped one goes on. Seeds come first in
   the order, so a study cut short has every method on its first seeds.
2. ``evaluate``: every run's ``best.pt`` (picked on the validation seeds), No-VSL, DVS-Rule,
   lane MTFC and the best constant plan known (:data:`CONSTANT_PLAN`), on the 24 test seeds,
   paired against No-VSL (``--out/eval/paired.csv``); the graph's value, DVS-RG − DVS-PPO
   paired per seed; the learning curves (``dvs_rg.report``); each run's state's value
   (``python -m dvs_rg.state_value``: its policy minus its constant projection).
3. ``policies``: each run's selected policy copied to ``policies/lanedrop_eidm/<method>_seed<k>.pt``.

The targets also pair the learners with ``make state-dependent-congested``'s switching
reference (:data:`SWITCH_STUDY`) where its No-VSL episodes are this evaluation's own;
``--stage targets`` rewrites them from the committed ``episodes.csv`` without SUMO.

``--out/congested.json`` records the commands, seeds, configs, wall times and the targets.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from benchmarks.common import (
    add_wall,
    headroom_plan,
    load_record,
    other_no_vsl_seeds,
    run_command,
    state_values,
)
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import interval, signed

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "lanedrop_eidm"
EXPERIMENTS = ("rg_congested", "ppo_congested", "td3_congested")
#: Issue 35's learners started as the whole-box plan (``--experiments`` takes them too).
PLAN_EXPERIMENTS = ("rg_congested_plan", "ppo_congested_plan")
SEEDS = (0, 1, 2)
TEST_SEEDS = STUDY_TEST
#: The best constant plan known on this preset until the whole-box headroom search lands
#: (issue 21): lane 0 at v_max, lanes 1-3 at v_min, read off the DVS-TD3 policy that posts
#: the same limits on all 80 intervals (-13 % tts_system on 12 fresh seeds, issue 20).
#: The old headroom search's fitted plan was no control itself (all lanes at v_max).
CONSTANT_PLAN = (30.76, 12.88, 12.88, 12.88)
#: ``make state-dependent-congested``'s record: its switching reference's test rows are paired
#: with the learners here, once its No-VSL episodes are checked to be this evaluation's own.
SWITCH_STUDY = ROOT / "benchmarks/results/state_dependent" / SCENARIO / "summary.json"


def fitted_plan(summary: Path = ROOT / "benchmarks/results/headroom/summary.json") -> list[float]:
    """The constant plan DVS-RG is measured against: the headroom study's fixed plan for this
    preset when the whole-box search made it (its row records the ``search`` stages), else
    :data:`CONSTANT_PLAN`."""
    return headroom_plan(SCENARIO, summary) or list(CONSTANT_PLAN)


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


def finished(run: Path) -> bool:
    """Whether ``run`` holds a checkpoint of its last iteration."""
    config, history = run / "config.json", run / "history.json"
    if not (run / "checkpoint.pt").is_file() or not config.is_file() or not history.is_file():
        return False
    iterations = json.loads(config.read_text())["algo"]["iterations"]
    return json.loads(history.read_text())[-1].get("iteration", 0) >= iterations


def state_value_markdown(state: dict[str, dict]) -> str:
    """A row per run: its constant projection, its policy minus the projection and its sampled
    policy minus the evaluated one (``tts_system``, veh·h, paired per test seed), and the
    std of each lane's limit within an episode."""
    def gap(e: dict | None) -> str:
        return "-" if not e else f"{interval(e['tts_system_diff'], e['tts_system_lo'], e['tts_system_hi'])}"

    lines = ["| run | constant projection (m/s) | state's value: policy − projection (veh·h) | "
             "limit std within an episode (m/s) | sampled with its training noise − policy (veh·h) |",
             "|---|---|---|---|---|"]  # fmt: skip
    for name, sv in state.items():
        plan = ", ".join(f"{v:.2f}" for v in sv["projection"])
        std = ", ".join(f"{v:.2f}" for v in sv["limit_std_within_episode"])
        lines.append(f"| {name} | {plan} | {gap(sv.get('policy_minus_projection'))} | {std} | "
                     f"{gap(sv.get('sampled_minus_policy'))} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def ship_policies(runs: list[Path], dest: Path) -> list[str]:
    """Each run's selected ``policy.pt`` as ``dest/<method>_seed<k>.pt``; the shipped files,
    relative to the repository where they lie in it (a record names no checkout's folder)."""
    dest.mkdir(parents=True, exist_ok=True)
    shipped = []
    for policy in sorted(r / "policy.pt" for r in runs if (r / "policy.pt").is_file()):
        target = dest / f"{policy.parent.name.replace('_congested', '')}.pt"
        shutil.copyfile(policy, target)
        shipped.append(str(_in_repo(target)))
    return shipped


def _in_repo(path: Path) -> Path:
    """``path`` relative to the repository, or as given where it lies outside."""
    try:
        return path.resolve().relative_to(ROOT)
    except ValueError:
        return path


def run_times(runs: Path) -> dict[str, float]:
    """Training minutes of each run, from its history (collection + updates; the
    validation episodes come on top)."""
    out = {}
    for history in sorted(runs.glob("*_seed*/history.json")):
        if not finished(history.parent):
            continue
        records = [r for r in json.loads(history.read_text()) if "timing" in r]
        out[history.parent.name] = (
            sum(r["timing"]["collect_s"] + r["timing"]["update_s"] for r in records) / 60
        )
    return out


def method_entry(entries: list[dict], method: str) -> dict | None:
    """The entry of ``method`` among paired ``entries``, or None."""
    return next((e for e in entries if e["method"] == method), None)


def _cell(e: dict | None, m: str) -> str:
    if e is None:
        return "-"
    return f"{interval(e[f'{m}_diff'], e[f'{m}_lo'], e[f'{m}_hi'])} ({signed(e[f'{m}_diff_%'], 1)} %)"


def _pair(rows: list[dict], method: str, baseline: str) -> dict | None:
    """``method − baseline`` paired per test seed (None when either is absent)."""
    from dvs_rg.evaluation.paired import paired_differences

    pair = [r for r in rows if r["method"] in (method, baseline)]
    return method_entry(paired_differences(pair, COLUMNS, baseline=baseline), method)


def time_to_solution(runs: list[Path], share: float = 0.05) -> dict[str, dict]:
    """Per run: the first validation whose ``tts_system`` beats the run's own No-VSL
    validation by ``share``, with the episodes and the wall minutes (collection, updates,
    validations) it took; None where no validation did."""
    out = {}
    for history in sorted(r / "history.json" for r in runs):
        records = json.loads(history.read_text())
        base = next((r["eval_no_control"]["tts_system"] for r in records if "eval_no_control" in r), None)
        config = json.loads((history.parent / "config.json").read_text())
        steps = config["env"]["sim"]["window_end"] - config["env"]["sim"]["window_begin"]
        per_episode = steps / config["env"]["sim"]["control_interval"]
        wall, found = 0.0, None
        for r in records:
            if "timing" not in r:
                continue
            t = r["timing"]
            wall += t["collect_s"] + t["update_s"] + t.get("validation_s", 0.0)
            if base is not None and "eval" in r and r["eval"]["tts_system"] <= (1 - share) * base:
                found = {"iteration": r["iteration"], "episodes": int(r["frames"] / per_episode),
                         "wall_min": wall / 60, "validation_tts_system": r["eval"]["tts_system"],
                         "no_vsl_validation_tts_system": base}  # fmt: skip
                break
        out[history.parent.name] = found
    return out


def switch_rows(rows: list[dict], study: Path | None) -> tuple[list[dict], str]:
    """The state-dependent study's switch rows, as ``episodes.csv`` rows of method and run
    ``switch``, with why they are or are not paired: they are only where the study's
    No-VSL episodes are this evaluation's, seed for seed (the same ``tts_system``)."""
    if study is None or not Path(study).is_file():
        return [], f"no switching reference ({study} absent)"
    record = json.loads(Path(study).read_text())
    ours = {r["seed"] for r in rows if r["method"] == "no_vsl"}
    differ = other_no_vsl_seeds(rows, record["rows"])
    if not ours or differ:
        return [], (f"switching reference not paired: {study}'s No-VSL episodes differ from this "
                    f"evaluation's on test seeds {differ[:6]}{' ...' if len(differ) > 6 else ''}")  # fmt: skip
    switch = [{**r, "method": "switch", "run": "switch"} for r in record["rows"]
              if r["method"] == "switch" and r["seed"] in ours]  # fmt: skip
    return switch, f"switching reference: {_in_repo(Path(study))} at {str(record.get('commit', '?'))[:7]}"


def learners(experiments: list[str]) -> tuple[str, str]:
    """The DVS-RG and DVS-PPO experiments the targets name: issue 35's plan-started pair when
    they were asked for, else issue 20's."""
    if "rg_congested_plan" in experiments or "ppo_congested_plan" in experiments:
        return PLAN_EXPERIMENTS
    return EXPERIMENTS[0], EXPERIMENTS[1]


def write_targets(
    folder: Path, plan: list[float], pair: tuple[str, str] = ("rg_congested", "ppo_congested"),
    study: Path | None = None,
) -> dict:
    """From ``folder/episodes.csv``: the paired table per training run, the graph's value
    (DVS-RG − DVS-PPO per test seed and over training seeds, ``pair`` naming the two),
    DVS-RG against lane MTFC, the constant plan and the switching reference of ``study``
    (:func:`switch_rows`), and whether each target of issues 20 and 35 holds."""
    from dvs_rg.evaluation.paired import (
        across_runs,
        paired_differences,
        paired_markdown,
        per_run_differences,
        read_episodes,
    )
    from dvs_rg.evaluation.tables import csv_text

    rows = read_episodes(folder / "episodes.csv")
    switch, switch_note = switch_rows(rows, study)
    rows += switch
    entries = paired_differences(rows, COLUMNS)
    per_run = per_run_differences(rows, COLUMNS)
    atomic_write_text(folder / "paired_per_run.csv", csv_text(per_run))
    atomic_write_text(folder / "paired_per_run.md", paired_markdown(per_run, COLUMNS))
    rg_name, ppo_name = pair
    both = [r for r in rows if r["method"] in pair]
    graph = paired_differences(both, COLUMNS, baseline=ppo_name)
    if graph:  # both learners evaluated
        atomic_write_text(folder / "graph_value.csv", csv_text(graph))
        atomic_write_text(folder / "graph_value.md", paired_markdown(graph, COLUMNS, baseline=ppo_name))
    rg = method_entry(entries, rg_name)
    plan_name = "fixed[" + ",".join(f"{v:g}" for v in plan) + "]"
    trips_base = sum(r["trips"] for r in rows if r["method"] == "no_vsl") / max(
        1, sum(r["method"] == "no_vsl" for r in rows)
    )
    rg_runs = [e for e in per_run if e["method"].startswith(f"{rg_name}_seed")]
    vs_mtfc = _pair(rows, rg_name, "mtfc_lanes")
    vs_plan = _pair(rows, rg_name, plan_name)
    # issue 35: each training run against lane MTFC and the plan, paired per test seed
    def each_run_against(baseline: str) -> dict[str, dict | None]:
        return {e["method"]: _pair([{**r, "method": r["run"]} for r in rows if r["run"] in (e["method"], baseline)],
                                   e["method"], baseline)
                for e in rg_runs}  # fmt: skip

    runs_vs_mtfc, runs_vs_plan = each_run_against("mtfc_lanes"), each_run_against(plan_name)
    vs_switch = _pair(rows, rg_name, "switch") if switch else None
    runs_vs_switch = each_run_against("switch") if switch else {}
    targets: dict = {}
    if rg is not None:
        targets = {
            "DVS-RG tts_system CI below 0 (mean over training seeds)": rg["tts_system_hi"] < 0,
            "DVS-RG trips fall by at most 1 %": rg["trips_diff"] >= -0.01 * trips_base,
            "DVS-RG seeds that beat No-VSL alone (CI below 0)": sum(e["tts_system_hi"] < 0 for e in rg_runs),
            "DVS-RG training seeds": len(rg_runs),
            "DVS-RG − lane MTFC CI below 0": None if vs_mtfc is None else vs_mtfc["tts_system_hi"] < 0,
            "DVS-RG − constant plan CI below 0 (stretch)": None if vs_plan is None else vs_plan["tts_system_hi"] < 0,
        }
        if rg_name in PLAN_EXPERIMENTS:  # issue 35's targets for the runs started as the plan
            targets["DVS-RG − constant plan <= +1 veh·h (mean over training seeds)"] = (
                None if vs_plan is None else vs_plan["tts_system_diff"] <= 1.0
            )
            targets["DVS-RG training seeds worse than lane MTFC (mean difference > 0)"] = sum(
                e is not None and e["tts_system_diff"] > 0 for e in runs_vs_mtfc.values()
            )
        if switch:
            targets["DVS-RG − switch CI below 0 (stretch)"] = vs_switch["tts_system_hi"] < 0
    lines = ["| method − No-VSL | tts_system (veh·h) | trips | NPC |", "|---|---|---|---|"]
    methods = {e["method"] for e in entries}
    for e in entries + [e for e in per_run if e["method"] not in methods]:  # then each training run
        lines.append(
            f"| {e['method']} | {_cell(e, 'tts_system')} | {_cell(e, 'trips')} | {_cell(e, 'npc')} |"
        )
    g = method_entry(graph, rg_name)
    across = across_runs(rows, rg_name, ppo_name)
    lines += ["", f"DVS-RG is {rg_name}, DVS-PPO {ppo_name}.", ""] if rg_name != EXPERIMENTS[0] else [""]
    lines += [
        f"DVS-RG − lane MTFC per test seed: tts_system {_cell(vs_mtfc, 'tts_system')}",
        f"DVS-RG − constant plan {plan_name} per test seed: tts_system {_cell(vs_plan, 'tts_system')}",
        f"Graph's value, DVS-RG − DVS-PPO per test seed: tts_system {_cell(g, 'tts_system')}",
        "Graph's value over training seeds: " + _over_seeds(across),
    ]
    plan_across = None
    if rg_name in PLAN_EXPERIMENTS:
        plan_across = across_runs(rows, rg_name, plan_name)
        lines.append("DVS-RG − constant plan over training seeds: " + _over_seeds(plan_across))
        lines += [f"{name} − lane MTFC per test seed: tts_system {_cell(e, 'tts_system')}"
                  for name, e in runs_vs_mtfc.items()]  # fmt: skip
        lines += [f"{name} − constant plan per test seed: tts_system {_cell(e, 'tts_system')}"
                  for name, e in runs_vs_plan.items()]  # fmt: skip
        if g is not None:  # DVS-PPO against the same plan, and the graph's value per training seed
            by_run = [{**r, "method": r["run"]} for r in rows]
            ppo_vs_plan = _pair(rows, ppo_name, plan_name)
            lines.append(f"DVS-PPO − constant plan per test seed: tts_system {_cell(ppo_vs_plan, 'tts_system')}")
            lines.append("DVS-PPO − constant plan over training seeds: "
                         + _over_seeds(across_runs(rows, ppo_name, plan_name)))  # fmt: skip
            twins = {name: name.replace(rg_name, ppo_name, 1) for name in runs_vs_plan}
            lines += [f"{twin} − constant plan per test seed: tts_system "
                      f"{_cell(_pair(by_run, twin, plan_name), 'tts_system')}" for twin in twins.values()]  # fmt: skip
            lines += [f"{name} − {twin} per test seed: tts_system {_cell(_pair(by_run, name, twin), 'tts_system')}"
                      for name, twin in twins.items()]  # fmt: skip
    switch_across = None
    if switch:  # the switching reference of make state-dependent-congested, the same No-VSL episodes
        switch_across = across_runs(rows, rg_name, "switch")
        lines += ["", switch_note + ":",
                  f"DVS-RG − switch per test seed: tts_system {_cell(vs_switch, 'tts_system')}",
                  "DVS-RG − switch over training seeds: " + _over_seeds(switch_across)]  # fmt: skip
        lines += [f"{name} − switch per test seed: tts_system {_cell(e, 'tts_system')}"
                  for name, e in runs_vs_switch.items()]  # fmt: skip
        if g is not None:
            lines.append(f"DVS-PPO − switch per test seed: tts_system {_cell(_pair(rows, ppo_name, 'switch'), 'tts_system')}")
    elif study is not None:
        lines += ["", switch_note]
    lines += [
        "", "| target | holds |", "|---|---|",
    ]  # fmt: skip
    lines += [
        f"| {k} | {v if isinstance(v, bool | int) else ('-' if v is None else f'{v:.3g}')} |"
        for k, v in targets.items()
    ]
    atomic_write_text(folder / "targets.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    targets["rg_minus_mtfc"] = vs_mtfc
    targets["rg_minus_constant_plan"] = vs_plan
    targets["graph_value_over_training_seeds"] = across
    targets["runs_minus_mtfc"] = runs_vs_mtfc
    targets["runs_minus_constant_plan"] = runs_vs_plan
    targets["rg_minus_constant_plan_over_training_seeds"] = plan_across
    targets["switching_reference"] = switch_note
    targets["rg_minus_switch"] = vs_switch
    targets["runs_minus_switch"] = runs_vs_switch
    targets["rg_minus_switch_over_training_seeds"] = switch_across
    return targets


def _over_seeds(across: dict | None) -> str:
    """``diff [95 % CI over training seeds] (seeds …)``, or ``-`` where no run pairs."""
    if across is None:
        return "-"
    return f"{interval(across['diff'], across['lo'], across['hi'])} (seeds {','.join(across['training_seeds'])})"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.congested", description=__doc__)
    parser.add_argument("--stage", choices=("all", "train", "evaluate", "targets"), default="all",
                        help="targets: rewrite the targets from --out/eval/episodes.csv as committed (no SUMO)")
    parser.add_argument("--runs", type=Path, default=Path("runs/congested"))
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/congested")
    parser.add_argument("--policies", type=Path, default=ROOT / "policies" / SCENARIO)
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS),
                        choices=(*EXPERIMENTS, *PLAN_EXPERIMENTS))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(TEST_SEEDS))
    parser.add_argument("--jobs", type=int, default=2, help="parallel evaluation processes")
    parser.add_argument("--policy", nargs="+", type=Path, default=[], metavar="FILE",
                        help="shared policy files evaluated beside the runs (e.g. policies/lanedrop_eidm/td3_seed*.pt)")
    parser.add_argument("--keep-episodes", action="store_true",
                        help="keep the evaluation's episodes (OUT/eval/episodes.partial.jsonl) for a later one with more runs")  # fmt: skip
    parser.add_argument("--from-policies", action="store_true",
                        help="evaluate the shipped policies (--policies/<method>_seed<k>.pt) instead of the run "
                             "folders, where the runs are not on this machine: the learning curves, training "
                             "times and shipped files stay as recorded")  # fmt: skip
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every training run")
    args = parser.parse_args(argv)
    for seed in args.seeds:
        if seed < 0:
            parser.error(f"--seeds {seed} is not allowed: training seeds are whole numbers >= 0")
    for policy in args.policy:  # checked before hours of training, not at the evaluation after them
        if "=" in policy.name and not policy.is_file():
            parser.error(f"--policy {policy} looks like a Hydra override, which --policy swallowed: "
                         "put the training overrides before --policy")  # fmt: skip
        if not policy.is_file():
            parser.error(f"--policy {policy} is not a file: a policy file (policies/{SCENARIO}/*.pt)")
    plan = fitted_plan()
    args.out.mkdir(parents=True, exist_ok=True)
    record_file = args.out / "congested.json"
    record = load_record(record_file)
    py = sys.executable
    if args.stage == "targets":
        if not (args.out / "eval" / "episodes.csv").is_file():
            sys.exit(f"error: --stage targets: no {args.out / 'eval' / 'episodes.csv'}: run the evaluate stage first")
        record["targets"] = write_targets(args.out / "eval", plan, learners(args.experiments), SWITCH_STUDY)
        provenance.amend(args.out / "eval")
        atomic_write_text(record_file, json_text(record, indent=1, default=str))
        provenance.amend(args.out)  # congested.json's targets
        print(f"written: {args.out / 'eval' / 'targets.md'}")
        return
    if args.stage in ("all", "train"):
        for name, wall in train(args.runs, args.experiments, args.seeds, args.overrides).items():
            add_wall(record["wall_s"], name, wall)
    if args.stage in ("all", "evaluate"):
        # the chosen experiments' and seeds' finished runs only (a run still training is left out)
        folders = [args.runs / f"{exp}_seed{s}" for s in args.seeds for exp in args.experiments]
        runs = [str(f) for f in folders if finished(f)]
        shipped = [args.policies / f"{exp.replace('_congested', '')}_seed{s}.pt"
                   for s in args.seeds for exp in args.experiments]  # fmt: skip
        if args.from_policies:
            missing = [str(p) for p in shipped if not p.is_file()]
            if missing:
                sys.exit(f"error: --from-policies: no shipped policy {', '.join(missing)}")
            runs, args.policy = [], [*shipped, *args.policy]
        elif not runs:
            sys.exit(f"error: no finished runs of {args.experiments} under {args.runs}: run the train stage first")
        evaluate = [py, "-m", "dvs_rg.evaluate", *runs, "--out", str(args.out / "eval"),
                    "--jobs", str(args.jobs), "--mtfc-lanes", "--fixed", ",".join(f"{v:g}" for v in plan),
                    "--seeds", *map(str, args.test_seeds)]  # fmt: skip
        if args.policy:
            evaluate += ["--policy", *map(str, args.policy)]
        if args.keep_episodes:
            evaluate.append("--keep-episodes")
        if runs:
            record["wall_s"]["report"] = run_command([py, "-m", "dvs_rg.report", *runs, "--out", str(args.out),
                                               "--metric", "tts_system"])  # fmt: skip
        add_wall(record["wall_s"], "evaluate", run_command(evaluate))
        record["evaluate_command"] = " ".join(evaluate[1:])
        record["targets"] = write_targets(args.out / "eval", plan, learners(args.experiments), SWITCH_STUDY)
        if runs:
            record["time_to_solution"] = time_to_solution([Path(r) for r in runs])
            journal = args.out / "eval" / "episodes.partial.jsonl" if args.keep_episodes else None
            record["state_value"] = state_values([Path(r) for r in runs], args.jobs, args.test_seeds, journal,
                                                 record["wall_s"])  # fmt: skip
            atomic_write_text(args.out / "eval" / "state_value.md", state_value_markdown(record["state_value"]))
            record["policies"] = ship_policies([Path(r) for r in runs], args.policies)
        record["evaluated_runs"] = runs or [str(p) for p in args.policy]
        provenance.amend(args.out / "eval")  # its targets and state values: this command's
    record.update(
        {
            "scenario": SCENARIO,
            "experiments": args.experiments,
            "training_seeds": args.seeds,
            "test_demand_seeds": args.test_seeds,
            "fitted_open_loop_plan": plan,
        }
    )
    if not args.from_policies:  # where the runs are not here, their times and configs stay as recorded
        record["training_minutes"] = run_times(args.runs)
        record["runs"] = {p.parent.name: json.loads(p.read_text()) for p in sorted(args.runs.glob("*/config.json"))
                          if finished(p.parent)}  # fmt: skip
    atomic_write_text(record_file, json_text(record, indent=1, default=str))
    provenance.write(args.out, seeds=args.test_seeds, training_seeds=args.seeds)
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
