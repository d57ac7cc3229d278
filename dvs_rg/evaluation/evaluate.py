"""Evaluate trained runs and no control on the same held-out demand seeds.

``python -m dvs_rg.evaluate RUN_OR_SWEEP... --out DIR [--seeds 20001 ... | --episodes 8]``

No control (every lane at v_max), DVS-Rule and every trained run run the same episodes
(one per seed) through the same environment; a trained run's deterministic policy is read
from its ``best.pt`` (the best validation score during training, ``logger.select``; ``--checkpoint last``:
``checkpoint.pt``, the final policy). ``--policy FILE ...`` adds shared policy files
(``policy.pt``, :mod:`dvs_rg.training.policy`), each refused unless its scenario and lanes are the
ones its config builds here. Writes
``episodes.csv`` (one row per method and seed), ``table.csv`` and ``table.md`` (TST, AWT,
BT, NPC, delay, backlog and return as mean ± std, and the change against No-VSL in percent:
the shape of the paper's Table II), and ``paired.md``/``.csv``: each method's per-seed
difference against No-VSL with its 95 % confidence interval (:mod:`dvs_rg.evaluation.paired`).
"""

from __future__ import annotations

import sys
from dataclasses import asdict, replace
from pathlib import Path

if __name__ == "__main__":  # a typo is refused before torch and SUMO load (dvs_rg.evaluation.evaluate_cli)
    from dvs_rg.evaluation.evaluate_cli import parse as _parse_early

    _parse_early(sys.argv[1:], __doc__)

import numpy as np

from dvs_rg.algorithms.baselines import fixed_limits_policy
from dvs_rg.config.group_files import load_option, option_path
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.schemas import FaultConfig
from dvs_rg.config.seeds import first_test
from dvs_rg.core import provenance
from dvs_rg.core.errors import ConfigError, WorkerFailure
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.envs.setup import fault_transform
from dvs_rg.evaluation.evaluate_cli import ALWAYS, TEST_SEEDS, check_plan, parse
from dvs_rg.evaluation.figures import box_plots, time_space
from dvs_rg.evaluation.methods import (
    Method,
    baseline_env,
    find_run_dirs,
    load_policy_method,
    load_run,
    policy_file,
    saved_env,
    typed_section,
    unique_names,
    variant_policy,
)
from dvs_rg.evaluation.paired import paired_differences, paired_markdown, read_episodes
from dvs_rg.evaluation.tables import csv_text, gain_kept, markdown, robustness, table
from dvs_rg.rollout.action_path import ACTION_PATH
from dvs_rg.rollout.journal import JOURNAL, EpisodeJournal
from dvs_rg.rollout.runner import run_all, task_keys
from dvs_rg.sim.layouts import scenario_layout
from dvs_rg.training.checkpoint import CheckpointError


def evaluate(
    run_dirs: list[Path],
    seeds: list[int],
    out: Path,
    group: bool = True,
    fixed: list[list[float]] = (),
    faults: FaultConfig | None = None,
    jobs: int = 1,
    checkpoint: str = "best",
    controllers: list[tuple[str, object]] = (),
    policies: list[Path] = (),
    ray: str | None = None,
    keep_episodes: bool = False,
    time_to_teleport: int | None = None,
) -> list[dict]:
    """Evaluate no control, DVS-Rule and every run on ``seeds``, under the sensor-fault
    profile ``faults`` (default none), in ``jobs`` processes (or as Ray tasks on ``ray``); write the episodes, the table
    and the figures (box plots; time-space diagram of the first seed per method).
    ``checkpoint`` picks each run's policy: "best" (on the validation seeds) or "last".
    ``controllers``: more ``(name, policy factory)`` methods (``mtfc_policy()``);
    ``policies``: policy files (``policy.pt``), evaluated like runs (:func:`load_policy_method`).
    Finished episodes are kept in ``out/episodes.partial.jsonl`` as they finish and reused by
    a rerun; the file goes once the results are written, unless ``keep_episodes``.
    ``time_to_teleport``: every method's SUMO ``--time-to-teleport`` (None: as saved)."""
    methods = with_teleport(evaluated_methods(run_dirs, checkpoint, fixed, controllers, policies), time_to_teleport)
    base = baseline_env(methods)
    rows: list[dict] = []
    first_speeds: dict[str, np.ndarray] = {}
    try:  # before any episode: a folder that cannot be made fails now, not after hours
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out={str(out)!r} is not allowed: it cannot be made ({exc.strerror})") from None
    journal = EpisodeJournal(out / JOURNAL)
    total = len(methods) * len(seeds)
    found = sum(k in journal.done for k in task_keys(methods, seeds, faults))  # a journal may hold others too
    kept = f"; {found} finished episodes kept from an earlier run" if found else ""
    replaces = "; it replaces the results already there" if (out / "episodes.csv").exists() else ""
    print(f"[evaluate] {len(methods)} methods x {len(seeds)} seeds = {total} episodes into {out}{kept}{replaces}",
          file=sys.stderr, flush=True)  # fmt: skip
    journal.on_add = _progress(total, found)
    results = iter(run_all(methods, seeds, faults, jobs, ray, journal=journal))
    for name, method, _, _ in methods:
        label = method if group else name
        for _ in seeds:
            r, speeds = next(results)
            rows.append({"method": label, "run": name, **r})
            first_speeds.setdefault(label, speeds)
    entries = table(rows)
    atomic_write_text(out / "episodes.csv", csv_text(rows))
    atomic_write_text(out / "table.csv", csv_text(entries))
    atomic_write_text(out / "table.md", markdown(entries))
    paired = paired_differences(rows, COLUMNS)
    if paired:
        atomic_write_text(out / "paired.csv", csv_text(paired))
        atomic_write_text(out / "paired.md", paired_markdown(paired, COLUMNS))
    record = {
        "seeds": seeds,
        "runs": [str(d) for d in run_dirs],
        "policies": [str(policy_file(d, checkpoint)) for d in run_dirs] + [str(p) for p in policies],
        "faults": asdict(faults or FaultConfig()),
        "action_path": ACTION_PATH,
        "checkpoint": checkpoint,
        "fixed": [list(plan) for plan in fixed],
        "controllers": [name for name, _ in controllers],
        "grouped": group,
        "time_to_teleport": time_to_teleport,
    }
    atomic_write_text(out / "evaluation.json", json_text(record, indent=1))
    provenance.write(out, seeds=seeds)
    box_plots(rows, out)
    sim = base.sim
    layout = scenario_layout(sim)
    time_space(first_speeds, list(layout.lane_ids), sim.control_interval, sim.window_begin, out, layout.areas,
               seed=seeds[0])  # fmt: skip
    if not keep_episodes:
        journal.remove()  # every result is written: a rerun evaluates afresh
    return entries


def evaluated_methods(
    run_dirs: list[Path],
    checkpoint: str = "best",
    fixed: list[list[float]] = (),
    controllers: list[tuple[str, object]] = (),
    policies: list[Path] = (),
) -> list[Method]:
    """The methods that :func:`evaluate` runs, in its order: No-VSL and DVS-Rule (unless a
    run is of that experiment), the fixed plans, the other controllers, then the runs and
    policy files (named by their folders where two share a name)."""
    sources = [*run_dirs, *policies]
    loaded = [load_run(d, checkpoint) for d in run_dirs] + [load_policy_method(p) for p in policies]
    runs = unique_names(loaded, sources)
    base = baseline_env(runs)
    trained = {r.experiment for r in runs}
    methods = [Method(m, m, variant_policy(m), base) for m in ALWAYS if m not in trained]
    for limits in fixed:
        name = "fixed[" + ",".join(f"{v:g}" for v in limits) + "]"
        methods.append(Method(name, name, fixed_limits_policy(limits), base))
    methods += [Method(name, name, factory, base) for name, factory in controllers if name not in trained]
    return methods + runs


def with_teleport(methods: list[Method], time_to_teleport: int | None) -> list[Method]:
    """``methods`` with SUMO's ``--time-to-teleport`` set to ``time_to_teleport`` (None: as they are)."""
    if time_to_teleport is None:
        return methods
    return [m._replace(env_cfg=replace(m.env_cfg, sim=replace(m.env_cfg.sim, time_to_teleport=time_to_teleport)))
            for m in methods]  # fmt: skip


def _progress(total: int, done: int):
    """A progress line on stderr every tenth of the episodes (and at the last), so that a
    long evaluation is never silent; plain lines, as they read in a log file too."""
    state = {"done": done, "shown": done * 10 // max(total, 1)}

    def step() -> None:
        state["done"] += 1
        tenth = state["done"] * 10 // max(total, 1)
        if tenth > state["shown"] or state["done"] == total:
            state["shown"] = tenth
            print(f"[evaluate] {state['done']}/{total} episodes", file=sys.stderr, flush=True)

    return step


def fault_profile(name: str) -> FaultConfig:
    """The profile ``conf/faults/NAME.yaml`` (or a path to such a file), validated."""
    values = load_option("faults", option_path("faults", name, "--faults", "profiles"))
    profile: FaultConfig = typed_section(FaultConfig, values)
    fault_transform(profile)  # checks kind and rate now, before SUMO starts
    return profile


def main(argv: list[str] | None = None) -> None:
    parser, args = parse(argv, __doc__)
    try:
        profiles = {name: fault_profile(name) for name in args.faults or []}
    except ConfigError as exc:
        parser.error(str(exc))
    seeds = list(args.seeds or TEST_SEEDS)
    if args.episodes is not None:  # the first N test seeds (--episodes 24: those of every claimed result)
        seeds = seeds[: args.episodes] if args.seeds else list(first_test(args.episodes))
    run_dirs = find_run_dirs(args.runs)
    if args.runs and not run_dirs:
        parser.error(f"no checkpoint.pt under {[str(p) for p in args.runs]}")
    try:
        base = saved_env(run_dirs, args.policy, args.checkpoint)
    except (CheckpointError, ConfigError) as exc:
        parser.error(str(exc))
    fixed = []
    for plan in args.fixed:
        try:
            fixed.append(check_plan(plan, base.sim))
        except ConfigError as exc:
            parser.error(str(exc))
    controllers = [(v, variant_policy(v)) for v in args.controller]

    def table_for(folder: Path, profile: FaultConfig | None) -> list[dict]:
        try:
            return evaluate(run_dirs, seeds, folder, not args.per_run, fixed, profile, args.jobs,
                            args.checkpoint, controllers, args.policy, args.ray, args.keep_episodes,
                            args.time_to_teleport)  # fmt: skip
        except (CheckpointError, ConfigError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        except WorkerFailure as exc:
            kept = EpisodeJournal(folder / JOURNAL).resumed
            print(f"error: {exc}; {kept} finished episodes are kept in {folder / JOURNAL}: "
                  "run the same command again to go on from there", file=sys.stderr)  # fmt: skip
            sys.exit(3)
        except KeyboardInterrupt:
            kept = EpisodeJournal(folder / JOURNAL).resumed
            print(f"\ninterrupted: {kept} finished episodes are kept in {folder / JOURNAL}; "
                  "run the same command again to go on from there", file=sys.stderr)  # fmt: skip
            sys.exit(130)

    if not profiles:
        print(markdown(table_for(args.out, None)))
        return
    for name, profile in profiles.items():
        print(f"## {name}\n\n{markdown(table_for(args.out / Path(name).stem, profile))}")
    print(write_robustness(args.out, [Path(name).stem for name in profiles]))


def write_robustness(out: Path, profiles: list[str]) -> str:
    """``out/robustness.md``/``.csv`` from each profile's ``episodes.csv``: every method's
    means per profile, then its paired change against No-VSL and the share of its fault-free
    gain it keeps (``tts_system``); the markdown."""
    rows = {name: read_episodes(out / name / "episodes.csv") for name in profiles}
    text, means = robustness({name: table(r) for name, r in rows.items()})
    text += "\n" + gain_kept({name: paired_differences(r, COLUMNS) for name, r in rows.items()})
    if any(r["run"] != r["method"] for r in rows[profiles[0]]):  # a method of several runs: each one too
        per_run = {name: paired_differences([{**x, "method": x["run"]} for x in r], COLUMNS) for name, r in rows.items()}
        text += "\nEach run:\n\n" + gain_kept(per_run)
    atomic_write_text(out / "robustness.md", text)
    atomic_write_text(out / "robustness.csv", csv_text(means))
    provenance.write(out, seeds=sorted({r["seed"] for r in rows[profiles[0]]}), profiles=profiles)
    return text


if __name__ == "__main__":
    main()
