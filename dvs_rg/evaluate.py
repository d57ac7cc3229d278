"""Evaluate trained runs and no control on the same held-out demand seeds.

``python -m dvs_rg.evaluate RUN_OR_SWEEP... --out DIR [--seeds 20001 ... | --episodes 8]``

No control (every lane at v_max), DVS-Rule and every trained run run the same episodes
(one per seed) through the same environment; a trained run's deterministic policy is read
from its ``best.pt`` (the best validation score during training, ``logger.select``; ``--checkpoint last``:
``checkpoint.pt``, the final policy). ``--policy FILE ...`` adds shared policy files
(``policy.pt``, :mod:`dvs_rg.policy`), each refused unless its scenario and lanes are the
ones its config builds here. Writes
``episodes.csv`` (one row per method and seed), ``table.csv`` and ``table.md`` (TST, AWT,
BT, NPC, delay, backlog and return as mean ± std, and the change against No-VSL in percent:
the shape of the paper's Table II), and ``paired.md``/``.csv``: each method's per-seed
difference against No-VSL with its 95 % confidence interval (:mod:`dvs_rg.paired`).
"""

from __future__ import annotations

import csv
import io
import json
import sys
from collections import defaultdict
from collections.abc import Callable
from dataclasses import asdict, replace
from functools import partial
from pathlib import Path

if __name__ == "__main__":  # a typo is refused before torch and SUMO load (dvs_rg.evaluate_cli)
    from dvs_rg.evaluate_cli import parse as _parse_early

    _parse_early(sys.argv[1:], __doc__)

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.baselines import fixed_limits_policy, no_control_policy
from dvs_rg.algorithms.mtfc import MtfcConfig
from dvs_rg.algorithms.registry import CONTROLLERS, build_eval_actor, make_controller
from dvs_rg.algorithms.rule import RuleConfig
from dvs_rg.checkpoint import BEST, CheckpointError, load_checkpoint
from dvs_rg.config import EnvConfig, FaultConfig, ModelConfig
from dvs_rg.distributed import TaskRunner
from dvs_rg.envs.faults import LaneSensorFaults
from dvs_rg.envs.merge_env import lane_adjacency, make_env
from dvs_rg.envs.setup import configure, fault_transform
from dvs_rg.errors import ConfigError
from dvs_rg.evaluate_cli import CHECKPOINTS, TEST_SEEDS, parse
from dvs_rg.figures import box_plots, time_space
from dvs_rg.files import atomic_write_text
from dvs_rg.journal import JOURNAL, EpisodeJournal, episode_key
from dvs_rg.metric_registry import COLUMNS
from dvs_rg.paired import paired_differences, paired_markdown
from dvs_rg.policy import check_fingerprint, fingerprint, load_policy
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.session import controlled_lanes, scenario_layout

#: Table columns. ``tts_system`` and ``trips`` count every vehicle, queued for insertion
#: too, so holding traffic outside the network cannot improve them (TST and AWT can).


def _env(env_cfg: EnvConfig, seeds: list[int], faults: FaultConfig | None = None) -> EnvBase:
    env = make_env(env_cfg.sim, demand_seeds=seeds, seed=0)
    return configure(env, env_cfg, training=False, faults=faults or FaultConfig())


def _typed(schema, values: dict):
    """``values`` (a run's saved config section) as ``schema``, defaults for newer keys."""
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), values))


def policy_file(run_dir: Path, checkpoint: str = "best") -> Path:
    """The file ``checkpoint`` reads in ``run_dir``: ``best.pt`` (the policy of the best
    validation score, ``logger.select``) when asked for and present, else ``checkpoint.pt`` (the last)."""
    if checkpoint not in CHECKPOINTS:
        raise ConfigError(f"checkpoint={checkpoint!r} is not allowed: one of {CHECKPOINTS}")
    best = Path(run_dir) / BEST
    return best if checkpoint == "best" and best.exists() else Path(run_dir) / "checkpoint.pt"


def load_run(run_dir: Path, checkpoint: str = "best") -> tuple[str, str, torch.nn.Module, EnvConfig]:
    """A trained run's name, experiment, deterministic policy and environment config;
    ``checkpoint`` picks its policy (:func:`policy_file`)."""
    state = load_checkpoint(policy_file(run_dir, checkpoint))
    return _method(state["config"], state["actor"], run_dir)


def check_policy(path: Path) -> dict:
    """A policy file's contents, refused (:class:`CheckpointError`) unless the scenario
    that its config builds here is the one it was trained on (name, lanes, network hash)."""
    state = load_policy(path)
    env_cfg: EnvConfig = _typed(EnvConfig, state["config"]["env"])
    check_fingerprint(path, state["fingerprint"], fingerprint(env_cfg.sim))
    return state


def load_policy_method(path: Path) -> tuple[str, str, torch.nn.Module, EnvConfig]:
    """A policy file's name, experiment, deterministic policy and environment config, as
    :func:`load_run` gives them for a run; checked against this scenario (:func:`check_policy`)."""
    state = check_policy(path)
    return _method(state["config"], state["actor"], path)


def _method(raw: dict, actor_state: dict, source: Path) -> tuple[str, str, torch.nn.Module, EnvConfig]:
    """The method of a saved config and actor: ``(name, experiment, policy, env_cfg)``."""
    env_cfg: EnvConfig = _typed(EnvConfig, raw["env"])
    model: ModelConfig = _typed(ModelConfig, raw["model"])
    name = raw["algo"]["name"]
    if name in CONTROLLERS:
        rule = _typed(RuleConfig, raw.get("rule", {}))
        mtfc = _typed(MtfcConfig, raw.get("mtfc", {}))
        policy = None if name == "no_vsl" else partial(_controller, name, rule, mtfc=mtfc)
        return f"{raw['experiment']}_seed{raw['seed']}", raw["experiment"], policy, env_cfg
    env = _env(_spec_window(env_cfg), [0])
    try:
        actor = build_eval_actor(model, name, env, lane_adjacency(env_cfg.sim))
    finally:
        env.close()
    try:
        actor.load_state_dict(actor_state)
    except RuntimeError as exc:
        raise CheckpointError(f"{source}: the saved actor does not fit its config ({exc})") from None
    return f"{raw['experiment']}_seed{raw['seed']}", raw["experiment"], actor, env_cfg


def _spec_window(env_cfg: EnvConfig) -> EnvConfig:
    """``env_cfg`` with a one-interval window: enough to read the specs without a long run."""
    sim = env_cfg.sim
    return replace(env_cfg, sim=replace(sim, window_end=sim.window_begin + sim.control_interval))


def _controller(name: str, rule: RuleConfig, env: EnvBase, mtfc: MtfcConfig | None = None):
    return make_controller(name, env, env.base_env.layout, rule, mtfc)


def rule_policy(env: EnvBase):
    """DVS-Rule with its default thresholds, on ``env``'s layout and limits."""
    return _controller("rule", RuleConfig(), env)


class mtfc_policy:  # noqa: N801 (used like rule_policy)
    """MTFC with ``config`` (default: the uniform loop's starting gains) on ``env``'s layout
    and limits. Called with the env, it returns the policy (picklable, for parallel
    evaluation): ``run_episodes(mtfc_policy(MtfcConfig(k_p=1.0)), env_cfg, seeds)``."""

    def __init__(self, config: MtfcConfig | None = None) -> None:
        self.config = config or MtfcConfig()

    def __call__(self, env: EnvBase):
        return _controller("mtfc", RuleConfig(), env, self.config)


def run_episodes(
    policy,
    env_cfg: EnvConfig,
    seeds: list[int],
    speeds: list | None = None,
    faults: FaultConfig | None = None,
    on_episode: Callable[[dict, np.ndarray], None] | None = None,
) -> list[dict]:
    """One episode per seed. ``policy`` is a module (run deterministically), ``None`` for no
    control, or a function of the environment that returns a policy (``rule_policy``).
    ``env_cfg`` gives the simulation and the action path (shared limit, limit steps);
    ``faults`` a sensor-fault profile (default none). With ``speeds`` the lane speeds
    ``[decisions, lanes]`` of each episode are appended; ``on_episode(row, speeds)`` is
    called as each episode ends."""
    sim = env_cfg.sim
    env = _env(env_cfg, seeds, faults)
    rows = []
    try:
        if policy is None:
            policy = no_control_policy(env)
        elif not isinstance(policy, torch.nn.Module):
            policy = policy(env)
        corrupt = [t for t in env.transform if isinstance(t, LaneSensorFaults)]
        for seed in seeds:
            for t in corrupt:  # each episode's faults depend on its seed only, not on the order
                t.generator.manual_seed(fault_seed(faults.seed if faults else 0, seed))
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                td = env.rollout(sim.steps_per_episode, policy=policy)
            if speeds is not None:
                speeds.append(td["next", "lane_speed"].numpy())
            final = td["next", "metrics"][-1]
            row = {"seed": seed, "return": float(td["next", "reward"].sum())}
            row.update({k: float(final[k]) for k in COLUMNS if k != "return"})
            rows.append(row)
            if on_episode is not None:
                on_episode(row, td["next", "lane_speed"].numpy())
    finally:
        env.close()
    return rows


def fault_seed(profile_seed: int, demand_seed: int) -> int:
    """The fault generator's seed for one episode."""
    return int(np.random.SeedSequence([profile_seed, demand_seed]).generate_state(1)[0])


def _episode(task: tuple) -> tuple[dict, np.ndarray]:
    """One evaluation episode (a picklable unit of work for ``--jobs``)."""
    policy, env_cfg, seed, faults = task
    speeds: list = []
    row = run_episodes(policy, env_cfg, [seed], speeds, faults)[0]
    return row, speeds[0]


def run_all(
    methods: list,
    seeds: list[int],
    faults: FaultConfig | None,
    jobs: int = 1,
    ray: str | None = None,
    runner: TaskRunner | None = None,
    journal: EpisodeJournal | None = None,
) -> list:
    """``[(row, speeds)]`` for every method and seed, in order; in this process, in ``jobs``
    processes, or as Ray tasks on the cluster at ``ray`` ("local": a local instance); or
    wherever ``runner`` runs them (a pool kept across calls). Each episode depends only on
    its method and seed, so all give the same rows. With ``journal`` the episodes it holds
    are not run again and each new one is added to it as it ends."""
    own = runner is None
    runner = TaskRunner(jobs, ray) if own else runner
    tasks = [(name, policy, env_cfg, seed) for name, _, policy, env_cfg in methods for seed in seeds]
    keys = [episode_key(name, policy, env_cfg, seed, faults) for name, policy, env_cfg, seed in tasks]
    results: list = [journal.done.get(k) if journal else None for k in keys]
    todo = [i for i, r in enumerate(results) if r is None]

    def keep(i: int, row: dict, speeds: np.ndarray) -> None:
        results[i] = (row, speeds)
        if journal is not None:
            journal.add(keys[i], row, speeds)

    try:
        if runner.in_process:  # one environment for all the seeds of a method
            for start in range(0, len(tasks), len(seeds)):
                mine = [i for i in todo if start <= i < start + len(seeds)]
                if not mine:
                    continue
                _, policy, env_cfg, _ = tasks[start]
                pending = iter(mine)
                run_episodes(policy, env_cfg, [tasks[i][3] for i in mine], None, faults,
                             on_episode=lambda row, speeds, pending=pending: keep(next(pending), row, speeds))  # fmt: skip
        else:
            work = [(tasks[i][1], tasks[i][2], tasks[i][3], faults) for i in todo]
            for i, (row, speeds) in zip(todo, runner.imap(_episode, work), strict=True):
                keep(i, row, speeds)
    except BaseException:
        runner.terminate()  # Ctrl-C or a failure: no pool process goes on working
        raise
    finally:
        if own:
            runner.close()
    return results


def saved_env(run_dirs: list[Path], policies: list[Path], checkpoint: str = "best") -> EnvConfig:
    """The environment that the controllers that do not learn share with these runs and
    policy files, read from their saved configs: every file is checked (policies against
    this scenario, :func:`check_policy`) before SUMO starts."""
    envs = []
    for run_dir in run_dirs:
        raw = load_checkpoint(policy_file(run_dir, checkpoint))["config"]
        envs.append((f"{raw['experiment']}_seed{raw['seed']}", None, None, _typed(EnvConfig, raw["env"])))
    for path in policies:
        try:
            raw = check_policy(path)["config"]
        except CheckpointError as exc:
            raise CheckpointError(f"--policy {path}: {exc}") from None
        envs.append((str(path), None, None, _typed(EnvConfig, raw["env"])))
    return _baseline_env(envs)


def check_plan(plan: str, sim: SimConfig) -> list[float]:
    """The limits of ``--fixed PLAN`` (comma-separated m/s): one per controlled lane of
    ``sim``, each in [v_min, v_max], else a :class:`ConfigError` naming the plan as typed."""
    try:
        limits = [float(v) for v in plan.split(",")]
    except ValueError:
        raise ConfigError(f"--fixed {plan} is not allowed: comma-separated speeds in m/s") from None
    lanes = len(controlled_lanes(sim))  # read from the network; SUMO not started
    if len(limits) != lanes:
        raise ConfigError(
            f"--fixed {plan} is not allowed: {lanes} speeds, one per controlled lane ({len(limits)} given)"
        )
    if not all(sim.v_min <= v <= sim.v_max for v in limits):
        raise ConfigError(f"--fixed {plan} is not allowed: speeds in [{sim.v_min:g}, {sim.v_max:g}] m/s")
    return limits


def find_run_dirs(paths: list[Path]) -> list[Path]:
    found = []
    for path in paths:
        found += sorted(p.parent for p in Path(path).rglob("checkpoint.pt"))
    return found


def table(rows: list[dict], baseline: str = "no_vsl") -> list[dict]:
    """Mean ± std per method over its episodes, and the change against ``baseline`` (%)."""
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    base = {k: np.mean([r[k] for r in by_method[baseline]]) for k in COLUMNS} if baseline in by_method else {}
    out = []
    for method, group in by_method.items():
        entry: dict = {"method": method, "episodes": len(group)}
        for k in COLUMNS:
            values = np.array([r[k] for r in group])
            entry[k] = float(values.mean())
            entry[f"{k}_std"] = float(values.std())
            if base and base[k]:
                entry[f"{k}_change_%"] = float(100.0 * (values.mean() - base[k]) / abs(base[k]))
        out.append(entry)
    return out


def markdown(entries: list[dict]) -> str:
    head = "| method | episodes | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 2)]
    for e in entries:
        cells = []
        for k in COLUMNS:
            change = e.get(f"{k}_change_%")
            suffix = f" ({change:+.1f} %)" if change is not None and e["method"] != "no_vsl" else ""
            cells.append(f"{e[k]:.2f} ± {e[f'{k}_std']:.2f}{suffix}")
        lines.append(f"| {e['method']} | {e['episodes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _unique_names(runs: list, run_dirs: list[Path]) -> list:
    """Runs that share a name (``rg_seed0`` of two sweeps) are named by their folders."""
    names = [r[0] for r in runs]
    return [(str(d) if names.count(r[0]) > 1 else r[0], *r[1:]) for r, d in zip(runs, run_dirs, strict=True)]


def _baseline_env(runs: list) -> EnvConfig:
    """The controllers that do not learn run on the runs' simulation, DSA lanes controlled."""
    if not runs:
        return EnvConfig()
    sims = [replace(r[3].sim, controlled_areas=None) for r in runs]
    if any(sim != sims[0] for sim in sims):
        first = asdict(sims[0])
        differs = []
        for r, sim in zip(runs[1:], sims[1:], strict=True):
            fields_ = {k: v for k, v in asdict(sim).items() if first[k] != v}
            if fields_:
                shown = ", ".join(f"{k}={v!r} (not {first[k]!r})" for k, v in fields_.items())
                differs.append(f"{r[0]} has {shown}")
        raise CheckpointError(
            f"the runs simulate different scenarios and cannot share one table: against {runs[0][0]}, "
            + "; ".join(differs)
        )
    return EnvConfig(sim=sims[0])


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
) -> list[dict]:
    """Evaluate no control, DVS-Rule and every run on ``seeds``, under the sensor-fault
    profile ``faults`` (default none), in ``jobs`` processes (or as Ray tasks on ``ray``); write the episodes, the table
    and the figures (box plots; time-space diagram of the first seed per method).
    ``checkpoint`` picks each run's policy: "best" (on the validation seeds) or "last".
    ``controllers``: more ``(name, policy factory)`` methods (``mtfc_policy()``);
    ``policies``: policy files (``policy.pt``), evaluated like runs (:func:`load_policy_method`).
    Finished episodes are kept in ``out/episodes.partial.jsonl`` as they finish and reused by
    a rerun; the file goes once the results are written, unless ``keep_episodes``."""
    sources = [*run_dirs, *policies]
    loaded = [load_run(d, checkpoint) for d in run_dirs] + [load_policy_method(p) for p in policies]
    runs = _unique_names(loaded, sources)
    base = _baseline_env(runs)
    trained = {r[1] for r in runs}
    methods = [(m, m, p, base) for m, p in (("no_vsl", None), ("rule", rule_policy)) if m not in trained]
    for limits in fixed:
        name = "fixed[" + ",".join(f"{v:g}" for v in limits) + "]"
        methods.append((name, name, fixed_limits_policy(limits), base))
    methods += [(name, name, factory, base) for name, factory in controllers if name not in trained]
    methods += runs
    rows: list[dict] = []
    first_speeds: dict[str, np.ndarray] = {}
    try:  # before any episode: a folder that cannot be made fails now, not after hours
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out={str(out)!r} is not allowed: it cannot be made ({exc.strerror})") from None
    journal = EpisodeJournal(out / JOURNAL)
    total = len(methods) * len(seeds)
    kept = f"; {journal.resumed} finished episodes kept from an earlier run" if journal.resumed else ""
    replaces = "; it replaces the results already there" if (out / "episodes.csv").exists() else ""
    print(f"[evaluate] {len(methods)} methods x {len(seeds)} seeds = {total} episodes into {out}{kept}{replaces}",
          file=sys.stderr, flush=True)  # fmt: skip
    journal.on_add = _progress(total, journal.resumed)
    results = iter(run_all(methods, seeds, faults, jobs, ray, journal=journal))
    for name, method, _, _ in methods:
        label = method if group else name
        for _ in seeds:
            r, speeds = next(results)
            rows.append({"method": label, "run": name, **r})
            first_speeds.setdefault(label, speeds)
    entries = table(rows)
    atomic_write_text(out / "episodes.csv", _csv(rows))
    atomic_write_text(out / "table.csv", _csv(entries))
    atomic_write_text(out / "table.md", markdown(entries))
    paired = paired_differences(rows, COLUMNS)
    if paired:
        atomic_write_text(out / "paired.csv", _csv(paired))
        atomic_write_text(out / "paired.md", paired_markdown(paired, COLUMNS))
    record = {
        "seeds": seeds,
        "runs": [str(d) for d in run_dirs],
        "policies": [str(policy_file(d, checkpoint)) for d in run_dirs] + [str(p) for p in policies],
        "faults": asdict(faults or FaultConfig()),
    }
    atomic_write_text(out / "evaluation.json", json.dumps(record, indent=1))
    box_plots(rows, out)
    sim = base.sim
    layout = scenario_layout(sim)
    time_space(first_speeds, list(layout.lane_ids), sim.control_interval, sim.window_begin, out, layout.areas)
    if not keep_episodes:
        journal.remove()  # every result is written: a rerun evaluates afresh
    return entries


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


#: Sensor-fault profiles, one YAML file each (``conf/faults/NAME.yaml``).
FAULTS_DIR = Path(__file__).resolve().parents[1] / "conf" / "faults"


def fault_profile(name: str) -> FaultConfig:
    """The profile ``conf/faults/NAME.yaml`` (or a path to such a file), validated."""
    path = Path(name) if name.endswith((".yaml", ".yml")) else FAULTS_DIR / f"{name}.yaml"
    known = sorted(p.stem for p in FAULTS_DIR.glob("*.yaml"))
    if not path.is_file():
        raise ConfigError(f"--faults {name!r} is not allowed: known profiles are {known} (or a .yaml path)")
    values = OmegaConf.load(path)
    values.pop("defaults", None)
    profile: FaultConfig = _typed(FaultConfig, values)
    fault_transform(profile)  # checks kind and rate now, before SUMO starts
    return profile


def robustness(tables: dict[str, list[dict]], keys=("return", "awt", "tst")) -> tuple[str, list[dict]]:
    """One row per method, one column per profile and metric: the robustness study."""
    methods = list(dict.fromkeys(e["method"] for entries in tables.values() for e in entries))
    rows = []
    for method in methods:
        row: dict = {"method": method}
        for profile, entries in tables.items():
            entry = next((e for e in entries if e["method"] == method), None)
            for k in keys:
                row[f"{profile}:{k}"] = None if entry is None else entry[k]
                row[f"{profile}:{k}_std"] = None if entry is None else entry[f"{k}_std"]
        rows.append(row)
    head = "| method | " + " | ".join(f"{p}: {k}" for p in tables for k in keys) + " |"
    lines = [head, "|" + "---|" * (1 + len(tables) * len(keys))]
    for row in rows:
        cells = []
        for p in tables:
            for k in keys:
                v = row[f"{p}:{k}"]
                cells.append("-" if v is None else f"{v:.2f} ± {row[f'{p}:{k}_std']:.2f}")
        lines.append(f"| {row['method']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n", rows


def main(argv: list[str] | None = None) -> None:
    parser, args = parse(argv, __doc__)
    try:
        profiles = {name: fault_profile(name) for name in args.faults or []}
    except ConfigError as exc:
        parser.error(str(exc))
    seeds = list(args.seeds or TEST_SEEDS)
    if args.episodes is not None:
        seeds = seeds[: args.episodes]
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
    controllers = [("mtfc", mtfc_policy())] if args.mtfc else []
    if args.mtfc_lanes:
        controllers.append(("mtfc_lanes", mtfc_policy(MtfcConfig(variant="lanes"))))

    def table_for(folder: Path, profile: FaultConfig | None) -> list[dict]:
        try:
            return evaluate(run_dirs, seeds, folder, not args.per_run, fixed, profile, args.jobs,
                            args.checkpoint, controllers, args.policy, args.ray, args.keep_episodes)  # fmt: skip
        except (CheckpointError, ConfigError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        except KeyboardInterrupt:
            kept = EpisodeJournal(folder / JOURNAL).resumed
            print(f"\ninterrupted: {kept} finished episodes are kept in {folder / JOURNAL}; "
                  "run the same command again to go on from there", file=sys.stderr)  # fmt: skip
            sys.exit(130)

    if not profiles:
        print(markdown(table_for(args.out, None)))
        return
    tables = {}
    for name, profile in profiles.items():
        tables[name] = table_for(args.out / Path(name).stem, profile)
        print(f"## {name}\n\n{markdown(tables[name])}")
    text, rows = robustness(tables)
    atomic_write_text(args.out / "robustness.md", text)
    atomic_write_text(args.out / "robustness.csv", _csv(rows))
    print(text)


if __name__ == "__main__":
    main()
