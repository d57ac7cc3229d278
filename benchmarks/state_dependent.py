"""Does the best plan depend on the traffic? A constant plan against an oracle that knows it.

``python -m benchmarks.state_dependent PRESET [--per-condition 6] [--sobol 8] [--cmaes 8]``

A constant plan cannot react, so it is the bar a state-based controller must clear. On a
preset whose traffic varies by demand seed (``conf/scenario/lanedrop_eidm_incident.yaml``:
an incident on half the seeds; ``lanedrop_eidm_levels.yaml``: a demand level per seed),
each seed has a *condition*, drawn from the seed alone (:func:`condition_of`): "incident"
or "calm", or the third of the demand range its level falls in. This study

1. fits **the best constant plan** on validation seeds of every condition in equal numbers
   (``--per-condition`` each), with the headroom study's search that covers the whole box
   (:func:`dvs_rg.studies.search.box_search`: every corner, Sobol points, then CMA-ES);
2. fits **a constant plan per condition** on that condition's validation seeds alone, with
   the same search (the corners and Sobol points are the same plans, so their episodes are
   shared): the oracle plays, on each test seed, the plan of the seed's condition;
3. scores No-VSL, the constant plan, the oracle and lane MTFC (default gains) on the 24
   test seeds, paired per seed.

Oracle − constant is the headroom that only feedback can reach: what knowing the traffic
is worth to a plan. On a preset whose peak comes and goes (``peak_level``:
``lanedrop_eidm_peak``) the study is :mod:`benchmarks.peak_study` instead: the constant
plan, a time-of-day plan, a switching feedback reference and an oracle that knows each
seed's peak, fitted on ``--validation`` seeds, with a figure of one test seed's limits. On
a preset whose traffic does not vary by seed (``lanedrop_eidm``: one demand schedule, a
queue that grows) it is the same study without the oracle, on the first ``--validation``
seeds: does a plan that follows the clock or the occupancy beat one held all day?

Episodes are cached in the headroom study's cache for the preset
(``benchmarks/results/headroom/PRESET/episodes.jsonl``), so a rerun evaluates nothing
twice and is safe to stop. Writes ``--out/PRESET/summary.json`` and ``summary.md``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks.common import headroom_plan
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.seeds import STUDY_TEST, first_validation
from dvs_rg.core import provenance
from dvs_rg.core.errors import ConfigError, WorkerFailure
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import interval, signed
from dvs_rg.evaluation.paired import paired_differences
from dvs_rg.sim.config import SimConfig
from dvs_rg.studies.search import box_search

ROOT = Path(__file__).resolve().parents[1]
#: Validation seeds scanned for each condition's first ``--per-condition``.
POOL = 400
#: Metrics of the paired tables.
SHOWN = ("tts_system", "trips", "tst", "awt")

#: ``run(plan, seeds)``: one episode row per seed (``tts_system``, ``trips``, ...) for a
#: constant plan (m/s, one per controlled lane), or No-VSL for None.
Runner = Callable[[tuple[float, ...] | None, list[int]], list[dict]]


def condition_of(sim: SimConfig, seed: int) -> str:
    """Demand seed ``seed``'s traffic condition on ``sim``: "incident"/"calm", or the third
    of ``demand_scale_range`` its level falls in ("low", "mid", "high")."""
    if sim.incident_probability > 0:
        return "incident" if sim.incident(seed) is not None else "calm"
    if sim.demand_scale_range is not None:
        low, high = sim.demand_scale_range
        third = (sim.demand_level(seed) - low) / (high - low) * 3
        return ("low", "mid", "high")[min(2, int(third))]
    raise ConfigError(
        f"scenario {sim.scenario!r} has no varying traffic: a preset with incident_probability > 0 "
        "or a demand_scale_range is needed (e.g. lanedrop_eidm_incident, lanedrop_eidm_levels)"
    )


def varying(sim: SimConfig) -> bool:
    """Whether ``sim``'s traffic differs by demand seed beyond the simulation's own draws: an
    incident, a demand level or a peak drawn per seed."""
    return sim.incident_probability > 0 or sim.demand_scale_range is not None or sim.peak_level is not None


def split_seeds(condition: Callable[[int], str], pool: tuple[int, ...], per_condition: int) -> dict[str, list[int]]:
    """The first ``per_condition`` seeds of ``pool`` in each condition (in order of name)."""
    found: dict[str, list[int]] = {}
    for seed in pool:
        group = found.setdefault(condition(seed), [])
        if len(group) < per_condition:
            group.append(seed)
    short = {c: len(s) for c, s in found.items() if len(s) < per_condition}
    if short:
        raise ConfigError(f"--per-condition {per_condition} is not allowed: the pool holds only {short}")
    return dict(sorted(found.items()))


def _objective(rows: list[dict], base: list[dict]) -> float:
    """The searched score: the mean per-seed relative change of ``tts_system`` (lower is better)."""
    return float(np.mean([r["tts_system"] / b["tts_system"] - 1 for r, b in zip(rows, base, strict=True)]))


def fit(run: Runner, seeds: list[int], low: float, high: float, lanes: int, sobol: int, cmaes: int,
        corners: bool = True) -> dict:  # fmt: skip
    """The best constant plan on ``seeds``: its limits, validation score and evaluations."""
    base = run(None, seeds)

    def score(x: np.ndarray) -> float:
        return _objective(run(tuple(float(v) for v in x), seeds), base)

    result = box_search(score, [low] * lanes, [high] * lanes, sobol=sobol, cmaes=cmaes, seed=0, use_corners=corners)
    return {"plan": [round(float(v), 4) for v in result.best], "validation_change_pct": 100 * result.value,
            "evaluations": result.evaluations, "search": result.stage_counts()}  # fmt: skip


def study(
    run: Runner,
    condition: Callable[[int], str],
    *,
    low: float,
    high: float,
    lanes: int,
    per_condition: int = 6,
    sobol: int = 8,
    cmaes: int = 8,
    corners: bool = True,
    test_seeds: tuple[int, ...] = STUDY_TEST,
    pool: tuple[int, ...] = first_validation(POOL),
    extra: dict[str, Runner] | None = None,
) -> dict:
    """Fit the constant plan and the per-condition plans on validation seeds, then score
    them (and ``extra`` controllers) on ``test_seeds`` paired against No-VSL; the oracle
    plays each test seed's condition's plan. Returns the record of :func:`main`."""
    val = split_seeds(condition, pool, per_condition)
    everything = sorted(s for group in val.values() for s in group)
    constant = fit(run, everything, low, high, lanes, sobol, cmaes, corners)
    per_condition_fit = {c: fit(run, seeds, low, high, lanes, sobol, cmaes, corners) for c, seeds in val.items()}
    test = list(test_seeds)
    conditions = {s: condition(s) for s in test}
    for c in set(conditions.values()) - set(val):
        raise ConfigError(f"test seeds of condition {c!r} have no plan: no validation seed was in it")
    rows: list[dict] = []

    def add(method: str, got: list[dict]) -> None:
        rows.extend({**r, "method": method, "seed": s, "condition": conditions[s]} for r, s in zip(got, test, strict=True))

    add("no_vsl", run(None, test))
    add("constant", run(tuple(constant["plan"]), test))
    oracle: dict[int, dict] = {}
    for c, fitted in per_condition_fit.items():  # one call per condition: its seeds run in parallel
        group = [s for s in test if conditions[s] == c]
        if group:
            oracle.update(zip(group, run(tuple(fitted["plan"]), group), strict=True))
    add("oracle", [oracle[s] for s in test])
    for name, runner in (extra or {}).items():
        add(name, runner(None, test))
    metrics = tuple(m for m in COLUMNS if all(m in r for r in rows))
    paired = paired_differences(rows, metrics)
    gap = paired_differences([r for r in rows if r["method"] in ("constant", "oracle")], metrics, baseline="constant")
    by_condition = {
        c: paired_differences([r for r in rows if r["condition"] == c], metrics)
        for c in sorted(set(conditions.values()))
    }
    return {
        "validation_seeds": val, "test_seeds": test, "test_conditions": {str(s): c for s, c in conditions.items()},
        "constant": constant, "per_condition": per_condition_fit,
        "paired": paired, "oracle_minus_constant": gap[0] if gap else None, "by_condition": by_condition,
        "rows": rows,
    }  # fmt: skip


def markdown(name: str, record: dict) -> str:
    """The study's tables: the plans, the paired changes, and the oracle's gap."""
    lines = [f"# Does the best plan depend on the traffic? `{name}`", ""]
    counts = {c: list(record["test_conditions"].values()).count(c) for c in record["per_condition"]}
    lines += ["| plan | fitted on | limits (m/s) | validation tts_system | evaluations |", "|---|---|---|---|---|"]
    fits = [("constant", "every condition", record["constant"])]
    fits += [(f"oracle: {c}", f"{c} seeds", f) for c, f in record["per_condition"].items()]
    for label, on, f in fits:
        plan = ", ".join(f"{v:.2f}" for v in f["plan"])
        lines.append(f"| {label} | {on} | {plan} | {signed(f['validation_change_pct'], 1)} % | {f['evaluations']} |")
    lines += ["", f"Paired against No-VSL on {len(record['test_seeds'])} test seeds ({counts}), 95 % CI:", ""]
    lines.append("| method | " + " | ".join(f"{m} change [CI]" for m in SHOWN) + " | seeds better (tts) |")
    lines.append("|---|" + "---|" * (len(SHOWN) + 1))
    for e in record["paired"]:
        cells = [f"{interval(e[f'{m}_diff'], e[f'{m}_lo'], e[f'{m}_hi'])} ({signed(e[f'{m}_diff_%'], 1)} %)"
                 for m in SHOWN if f"{m}_diff" in e]  # fmt: skip
        lines.append(f"| {e['method']} | " + " | ".join(cells) + f" | {e['tts_system_better']}/{e['seeds']} |")
    gap = record["oracle_minus_constant"]
    if gap:
        lines += ["", f"**Oracle − constant** (what knowing the traffic is worth to a plan): tts_system "
                  f"{signed(gap['tts_system_diff'])} veh·h [{signed(gap['tts_system_lo'])}, {signed(gap['tts_system_hi'])}] "
                  f"({signed(gap['tts_system_diff_%'], 1)} % of the constant plan's), better on "
                  f"{gap['tts_system_better']}/{gap['seeds']} seeds."]  # fmt: skip
    lines += ["", "By condition (tts_system change against No-VSL, 95 % CI):", ""]
    lines += ["| condition | seeds | " + " | ".join(e["method"] for e in record["paired"]) + " |",
              "|---|---|" + "---|" * len(record["paired"])]  # fmt: skip
    for c, entries in record["by_condition"].items():
        base = [r["tts_system"] for r in record["rows"] if r["method"] == "no_vsl" and r["condition"] == c]
        scale = 100.0 / abs(float(np.mean(base)))  # the CI in percent of No-VSL's mean, as the change
        cells = {e["method"]: f"{signed(e['tts_system_diff_%'], 1)} % [{signed(scale * e['tts_system_lo'], 1)}, "
                              f"{signed(scale * e['tts_system_hi'], 1)}]" for e in entries}  # fmt: skip
        n = entries[0]["seeds"] if entries else 0
        lines.append(f"| {c} | {n} | " + " | ".join(cells.get(e["method"], "") for e in record["paired"]) + " |")
    return "\n".join(lines) + "\n"


def sumo_runner(name: str, jobs: int, cache_root: Path, overrides: list[str] = ()):
    """The preset's :data:`Runner` on real SUMO episodes through the headroom study's cache,
    and lane MTFC's; with the simulation config and the controlled lanes."""
    from dvs_rg.algorithms.baselines import PiecewisePlan
    from dvs_rg.algorithms.mtfc import MtfcConfig
    from dvs_rg.config.presets import scenario_preset
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import mtfc_policy
    from dvs_rg.rollout.episode_cache import Episodes
    from dvs_rg.sim.layouts import controlled_lanes

    label, sim, _ = scenario_preset(name, overrides)
    env_cfg = EnvConfig(sim=sim)
    folder = cache_root / label
    folder.mkdir(parents=True, exist_ok=True)
    episodes = Episodes(folder / "episodes.jsonl", jobs)

    def run(plan, seeds):
        factory = None if plan is None else PiecewisePlan((tuple(plan),), sim.window_begin, sim.window_end)
        return episodes.run(factory, env_cfg, list(seeds))

    def mtfc(_, seeds):
        return episodes.run(mtfc_policy(MtfcConfig(variant="lanes")), env_cfg, list(seeds))

    return run, mtfc, sim, len(controlled_lanes(sim)), episodes


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.state_dependent", description=__doc__.split("\n\n")[0])
    parser.add_argument("preset", help="a preset (conf/scenario/) or a road file (docs/guide/roads.md): one whose "
                        "traffic varies by seed, or (the peak study without its oracle) one whose does not")  # fmt: skip
    parser.add_argument("--per-condition", type=int, default=6, help="validation seeds per condition")
    parser.add_argument("--validation", type=int, default=4,
                        help="a peak preset: validation seeds, half with an onset in the early half of its range; "
                             "a preset with one schedule: the first this many")  # fmt: skip
    parser.add_argument("--min-hold", type=int, default=4, help="a peak preset: the switch's hold (intervals)")
    parser.add_argument("--first-validation", action="store_true",
                        help="a peak preset: the first --validation seeds, whatever their peaks (the first run's)")
    parser.add_argument("--refine-plans", action="store_true",
                        help="a peak preset: search the clock's, switch's and oracle's plans again (a second stage)")  # fmt: skip
    parser.add_argument("--constant", choices=("fit", "headroom"), default="fit",
                        help="a peak or fixed preset: the constant plan fitted here (fit), or the headroom "
                             "study's whole-box plan for the preset as given (headroom), which the clock and "
                             "the switch then start from")  # fmt: skip
    parser.add_argument("--sobol", type=int, default=8)
    parser.add_argument("--cmaes", type=int, default=8)
    parser.add_argument("--corners", type=int, choices=(0, 1), default=1, help="every corner of the box first (1)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="a simulation parameter over the preset's (repeatable)")
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(STUDY_TEST))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cache", type=Path, default=ROOT / "benchmarks/results/headroom",
                        help="the headroom study's results folder, whose PRESET/episodes.jsonl caches the episodes")  # fmt: skip
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/state_dependent")
    args = parser.parse_args(argv)
    for flag in ("per_condition", "jobs", "validation", "min_hold"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')} {getattr(args, flag)} is not allowed: a number >= 1")
    args.constant_plan = headroom_plan(args.preset) if args.constant == "headroom" else None
    if args.constant == "headroom" and args.constant_plan is None:  # before any episode runs
        sys.exit(f"error: --constant headroom: the headroom study has no whole-box plan for {args.preset!r} "
                 "(benchmarks/results/headroom/summary.json): run it first, or pass --constant fit")  # fmt: skip
    try:
        run, mtfc, sim, lanes, episodes = sumo_runner(args.preset, args.jobs, args.cache, args.overrides)
        started = time.perf_counter()
        if sim.peak_level is not None or not varying(sim):
            return peak_main(args, sim, lanes, episodes, started)
        record = study(run, lambda s: condition_of(sim, s), low=sim.v_min, high=sim.v_max, lanes=lanes,
                       per_condition=args.per_condition, sobol=args.sobol, cmaes=args.cmaes, corners=bool(args.corners),
                       test_seeds=tuple(args.test_seeds), extra={"mtfc_lanes": mtfc})  # fmt: skip
    except ConfigError as exc:
        sys.exit(f"error: {exc}")
    except WorkerFailure as exc:  # one line: the finished episodes are in the headroom cache
        sys.exit(f"error: {exc}; the finished episodes are kept in {args.cache}: run the same command again")
    episodes.close()
    record = {**_head(args, started, episodes), **record}
    folder = args.out / args.preset
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / "summary.json", json_text(record, indent=1))
    text = markdown(args.preset, record)
    atomic_write_text(folder / "summary.md", text)
    validation = record["validation_seeds"]  # by condition
    provenance.write(folder, command=record["command"].split(),
                     seeds=[*(s for seeds in validation.values() for s in seeds), *record["test_seeds"]])  # fmt: skip
    print(text)


def _head(args, started: float, episodes) -> dict:
    """What a study's record opens with: the preset, the command, the commit, the date, the
    wall time and the episodes it computed."""
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    return {"preset": args.preset, "command": " ".join(["python -m benchmarks.state_dependent", *sys.argv[1:]]),
            "commit": commit, "date": time.strftime("%Y-%m-%d"), "wall_s": round(time.perf_counter() - started, 1),
            "episodes_computed": episodes.computed}  # fmt: skip


def peak_main(args, sim: SimConfig, lanes: int, episodes, started: float) -> None:
    """The feedback study on a peak preset (:mod:`benchmarks.peak_study`): its summary,
    table, figure and provenance in ``--out/PRESET``."""
    from benchmarks import peak_study
    from dvs_rg.algorithms.mtfc import MtfcConfig
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import mtfc_policy

    env_cfg = EnvConfig(sim=sim)

    def run(factory, seeds):
        return episodes.run(factory, env_cfg, list(seeds))

    if args.first_validation or sim.peak_level is None:  # no peak: no halves to balance
        validation = list(first_validation(args.validation))
    else:  # as many early as late peaks: validation seeds drawn in order are the luck of the draw
        if args.validation % 2:
            sys.exit(f"error: --validation {args.validation} is not allowed: an even number (half early, half late)")
        halves = split_seeds(lambda s: peak_study.onset_half(sim, s), first_validation(POOL), args.validation // 2)
        validation = sorted(s for seeds in halves.values() for s in seeds)
    try:
        record = peak_study.peak_study(run, sim, lanes, validation=validation, test_seeds=list(args.test_seeds),
                                       sobol=args.sobol, cmaes=args.cmaes, min_hold=args.min_hold,
                                       refine=args.refine_plans, constant_plan=args.constant_plan,
                                       extra={"mtfc_lanes": mtfc_policy(MtfcConfig(variant="lanes"))})  # fmt: skip
    except WorkerFailure as exc:
        sys.exit(f"error: {exc}; the finished episodes are kept in {args.cache}: run the same command again")
    finally:
        episodes.close()
    record = {**_head(args, started, episodes), **record}
    folder = args.out / args.preset
    folder.mkdir(parents=True, exist_ok=True)
    seed = record["test_seeds"][0]
    fams = peak_study.families(sim, lanes, args.min_hold)
    traces = {"no_vsl": peak_study.trace(None, env_cfg, seed)}
    for name in ("constant", "clock", "switch"):
        traces[name] = peak_study.trace(fams[name].build(np.array(record["fitted"][name]["point"])), env_cfg, seed)
    base = sim.spec().origins[0].hourly_volumes[sim.window_begin // 3600] * sim.demand_scale
    peak_study.figure(traces, sim, seed, base, folder / f"limits_seed{seed}.png")
    record["figure"] = {"seed": seed, "file": f"limits_seed{seed}.png",
                        "tts_system": {n: tr["metrics"]["tts_system"] for n, tr in traces.items()}}  # fmt: skip
    atomic_write_text(folder / "summary.json", json_text(record, indent=1))
    text = peak_study.markdown(args.preset, record)
    atomic_write_text(folder / "summary.md", text)
    atomic_write_text(folder / "table.md", peak_study.markdown(args.preset, record, title=False))
    provenance.write(folder, command=record["command"].split(), seeds=[*validation, *record["test_seeds"]])
    print(text)


if __name__ == "__main__":
    main()
