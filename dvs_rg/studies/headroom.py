"""How much can any controller gain on a scenario? Open-loop plans and feedback, searched.

``python -m dvs_rg.headroom SCENARIO [--set KEY=VALUE ...] --out benchmarks/results/headroom``

``SCENARIO`` is a preset of ``conf/scenario/`` (or a YAML path); ``--set`` changes one of
its simulation values. For that scenario the study

- fits open-loop limit plans on the validation seeds with a search that covers the whole
  box (:func:`dvs_rg.studies.search.box_search`: every corner, a Sobol design, then CMA-ES from the
  best point): ``fixed`` (one limit per controlled lane all window long) and ``piecewise``
  (``--segments`` equal time segments, one limit per lane each);
- tunes the feedback controllers that do not learn on the validation seeds: MTFC
  (uniform and lane-differentiated) by CMA-ES on their gains and target, the switching
  reference on its thresholds and plan; DVS-Rule as it is;
- scores each fitted controller on the test seeds, paired against No-VSL on every seed,
  for both objectives: ``efficiency`` (the system's total time ``tts_system``) and
  ``safety`` (NPC, with ``tts_system`` not allowed to grow: the search minimises
  NPC change + 4 × max(0, TTS change));
- fits a piecewise plan on each of the first ``--per-seed`` test seeds *on that seed*:
  in a deterministic simulation every closed-loop run is some open-loop sequence, so this
  bounds what a controller could gain on the seed (loosely: the best of many plans on one
  chaotic seed is partly luck).

Every episode is cached in ``OUT/SCENARIO/episodes.jsonl`` (the open-loop searches' points
depend on their seed only, so a rerun replays them from the cache) and every feedback and
per-seed search in an Optuna SQLite study, so a stopped study resumes where it stopped. ``OUT/SCENARIO/rows.json`` holds
the scenario's rows; ``OUT/summary.json``, ``summary.md`` and ``headroom.png`` gather every
scenario under ``OUT``.
"""

from __future__ import annotations

import sys

if __name__ == "__main__":  # a typo is refused before torch and SUMO load (dvs_rg.studies.headroom_cli)
    from dvs_rg.studies.headroom_cli import parse as _parse_early

    _parse_early(sys.argv[1:], __doc__)

import json
import time
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from dvs_rg.algorithms.baselines import PiecewisePlan
from dvs_rg.config.controllers import VARIANTS, headroom_rows
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.presets import scenario_preset
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.errors import ConfigError, WorkerFailure
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.evaluation.paired import ci_half_width
from dvs_rg.rollout.episode_cache import Episodes, describe
from dvs_rg.studies.headroom_cli import KINDS, OBJECTIVES, TEST_SEEDS, VAL_SEEDS, Budget, corner_groups, parse
from dvs_rg.studies.headroom_summary import meets_bar, row_id, row_order, summary_markdown, write_summary

#: Weight of a TTS increase in the safety objective (NPC change + w · max(0, TTS change)).
SAFETY_TTS_WEIGHT = 4.0


# -- statistics --------------------------------------------------------------------------------
def paired_change(
    rows: list[dict], base: list[dict], metric: str
) -> tuple[float, float | None, float | None]:
    """Mean per-seed difference against ``base`` in percent of the base mean, and its 95 %
    CI (Student's t over the seeds; None for one seed)."""
    diffs = np.array([r[metric] - b[metric] for r, b in zip(rows, base, strict=True)])
    scale = abs(float(np.mean([b[metric] for b in base]))) or 1.0
    mean = float(diffs.mean())
    if len(diffs) < 2:
        return 100 * mean / scale, None, None
    half = ci_half_width(diffs)
    return 100 * mean / scale, 100 * (mean - half) / scale, 100 * (mean + half) / scale


def objective_value(rows: list[dict], base: list[dict], objective: str) -> float:
    """The searched score (lower is better): mean per-seed relative change of ``tts_system``
    (efficiency), or of NPC plus a penalty on a TTS increase (safety)."""
    tts = float(np.mean([r["tts_system"] / b["tts_system"] - 1 for r, b in zip(rows, base, strict=True)]))
    if objective == "efficiency":
        return tts
    npc = float(np.mean([r["npc"] / max(b["npc"], 1.0) - 1 for r, b in zip(rows, base, strict=True)]))
    return npc + SAFETY_TTS_WEIGHT * max(0.0, tts)


# -- the study ---------------------------------------------------------------------------------
@dataclass
class Study:
    """One scenario's headroom study."""

    name: str
    env_cfg: EnvConfig
    params: dict
    out: Path
    budget: Budget = field(default_factory=Budget)
    val_seeds: list[int] = field(default_factory=lambda: list(VAL_SEEDS))
    test_seeds: list[int] = field(default_factory=lambda: list(TEST_SEEDS))
    objectives: tuple[str, ...] = OBJECTIVES
    kinds: tuple[str, ...] = KINDS
    jobs: int = 2
    progress: bool = True
    #: Run the episodes as Ray tasks on this cluster ("local": a local instance); None: processes.
    ray: str | None = None

    def __post_init__(self) -> None:
        self.folder = self.out / self.name
        self.folder.mkdir(parents=True, exist_ok=True)
        self.episodes = Episodes(self.folder / "episodes.jsonl", self.jobs, self.ray)
        from dvs_rg.sim.layouts import controlled_lanes, scenario_layout

        self.lane_ids = controlled_lanes(self.env_cfg.sim)
        self.lanes = len(self.lane_ids)
        self.layout = scenario_layout(self.env_cfg.sim)
        self.storage = f"sqlite:///{(self.folder / 'optuna.db').resolve()}"
        self._bar = None

    # -- helpers --
    def _run(self, factory, seeds) -> list[dict]:
        rows = self.episodes.run(factory, self.env_cfg, list(seeds))
        if self._bar is not None:
            self._bar.set_postfix(episodes=len(self.episodes.done), refresh=False)
        return rows

    def _plan(self, values: list[float], segments: int) -> PiecewisePlan:
        sim = self.env_cfg.sim
        limits = tuple(
            tuple(float(v) for v in values[i * self.lanes : (i + 1) * self.lanes]) for i in range(segments)
        )
        return PiecewisePlan(limits, sim.window_begin, sim.window_end)

    def _search(
        self,
        label: str,
        space: dict[str, tuple[float, float]],
        x0: dict[str, float],
        build,
        seeds: list[int],
        evals: int,
        objective: str,
    ) -> tuple[dict, float, int]:
        """CMA-ES over ``space`` from ``x0`` (enqueued as the first trial); the best params,
        their score and the completed evaluations. Resumes the study of the same name."""
        import optuna
        from optuna.samplers import CmaEsSampler

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        warnings.filterwarnings("ignore", message=".*x0.*deprecated", category=FutureWarning)
        sampler = CmaEsSampler(x0=x0, sigma0=None, seed=0, warn_independent_sampling=False)
        study = optuna.create_study(study_name=label, storage=self.storage, sampler=sampler,
                                    direction="minimize", load_if_exists=True)  # fmt: skip
        complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        if not study.trials:
            study.enqueue_trial(x0)
        base = self._run(None, seeds)
        for _ in range(evals - len(complete)):
            trial = study.ask()
            params = {k: trial.suggest_float(k, lo, hi) for k, (lo, hi) in space.items()}
            rows = self._run(build(params), seeds)
            study.tell(trial, objective_value(rows, base, objective))
            if self._bar is not None:
                self._bar.update(1)
        best = study.best_trial
        done = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
        return best.params, float(best.value), done

    def _lane_space(self, segments: int) -> tuple[dict, dict]:
        sim = self.env_cfg.sim
        keys = [f"s{s}_lane{j}" for s in range(segments) for j in range(self.lanes)]
        return {k: (sim.v_min, sim.v_max) for k in keys}, {k: sim.v_max for k in keys}

    def _plan_builder(self, segments: int):
        keys = list(self._lane_space(segments)[0])
        return lambda p: self._plan([p[k] for k in keys], segments)

    def _score(
        self, kind: str, objective: str, factory, evaluations: int, started: float, extra: dict
    ) -> dict:
        seeds = self.test_seeds
        base, rows = self._run(None, seeds), self._run(factory, seeds)
        tts = paired_change(rows, base, "tts_system")
        npc = paired_change(rows, base, "npc")
        trips = paired_change(rows, base, "trips")
        return {
            "scenario": self.name, "params": self.params, "kind": kind, "objective": objective,
            "seeds": len(seeds),
            "tts_system_change_pct": tts[0], "ci_low_pct": tts[1], "ci_high_pct": tts[2],
            "npc_change_pct": npc[0], "npc_ci_low_pct": npc[1], "npc_ci_high_pct": npc[2],
            "trips_change_pct": trips[0], "trips_ci_low_pct": trips[1],
            "evaluations": evaluations, "wall_s": round(time.perf_counter() - started, 1),
            "controller": describe(factory), **extra,
        }  # fmt: skip

    # -- the parts of the study --
    def open_loop(self, kind: str, objective: str) -> dict:
        """The corner-and-space-filling search, then CMA-ES, on the validation seeds
        (:func:`dvs_rg.studies.search.box_search`); its plan scored on the test seeds. Every episode
        comes from the cache when the search is rerun (its points depend on its seed only)."""
        from dvs_rg.studies.search import box_search

        started = time.perf_counter()
        segments = 1 if kind == "fixed" else self.budget.segments
        sim = self.env_cfg.sim
        n = segments * self.lanes
        base = self._run(None, self.val_seeds)

        def score(x) -> float:
            rows = self._run(self._plan([float(v) for v in x], segments), self.val_seeds)
            if self._bar is not None:
                self._bar.update(1)
            return objective_value(rows, base, objective)

        b = self.budget
        sobol, cma = (b.fixed_sobol, b.fixed) if kind == "fixed" else (b.piecewise_sobol, b.piecewise)
        # a group's lanes share a corner over all their segments
        lanes = [[s * self.lanes + j for s in range(segments) for j in group] for group in corner_groups(self.lane_ids)]
        result = box_search(score, [sim.v_min] * n, [sim.v_max] * n, sobol=sobol, cmaes=cma, corner_groups=lanes,
                            seed=0, use_corners=bool(b.corners))  # fmt: skip
        plan = self._plan([float(v) for v in result.best], segments)
        return self._score(kind, objective, plan, result.evaluations, started,
                           {"plan": [list(s) for s in plan.limits], "search": result.stage_counts(),
                            "validation_objective": result.value})  # fmt: skip

    def feedback(self, objective: str) -> list[dict]:
        """A row per headroom variant of the controller registry
        (:func:`~dvs_rg.config.controllers.headroom_rows`): as it is, or with its settings
        searched on the validation seeds like a plan."""
        from dvs_rg.evaluation.methods import variant_policy

        rows: list[dict] = []
        if self.env_cfg.sim.controlled_areas:  # DVS-Rule and MTFC set the DSA lanes only
            return rows
        sim = self.env_cfg.sim
        for variant, row in headroom_rows().items():
            started = time.perf_counter()
            if row.space is None:
                rows.append(self._score("feedback", objective, variant_policy(variant), 0, started, {"method": variant}))
                continue
            space, x0 = row.space(sim.v_min, sim.v_max, self.lanes, VARIANTS[variant][1]())

            def build(p, variant=variant, row=row):
                return variant_policy(variant, **row.settings(p, self.lanes))

            params, _, done = self._search(f"{variant}-{objective}", space, x0, build, self.val_seeds,
                                           self.budget.feedback, objective)  # fmt: skip
            gains = row.settings(params, self.lanes)
            rows.append(self._score("feedback", objective, variant_policy(variant, **gains), done, started,
                                    {"method": variant, "gains": gains}))  # fmt: skip
        return rows

    def per_seed(self, objective: str, scored: list[dict] = ()) -> dict:
        """Each of the first test seeds: a piecewise plan fitted on that very seed; the
        seed's best is the better of it and every controller of ``scored`` (rows of this
        study) on the seed, since each of their runs is an open-loop sequence too."""
        started = time.perf_counter()
        segments = self.budget.segments
        space, x0 = self._lane_space(segments)
        seeds = self.test_seeds[: self.budget.per_seed_seeds]
        others = [f for f in (self.factory_of(r) for r in scored) if f is not None]
        best_rows, search_rows, base_rows, done = [], [], [], 0
        for seed in seeds:
            params, _, n = self._search(f"per_seed{seed}-{objective}", space, x0, self._plan_builder(segments),
                                        [seed], self.budget.per_seed_evals, objective)  # fmt: skip
            done += n
            base = self._run(None, [seed])
            found = self._run(self._plan_builder(segments)(params), [seed])
            candidates = [found] + [self._run(f, [seed]) for f in others]
            best_rows += min(candidates, key=lambda rows: objective_value(rows, base, objective))
            search_rows += found
            base_rows += base
        tts = paired_change(best_rows, base_rows, "tts_system")
        npc = paired_change(best_rows, base_rows, "npc")
        return {
            "scenario": self.name, "params": self.params, "kind": "per_seed", "objective": objective,
            "seeds": len(seeds),
            "tts_system_change_pct": tts[0], "ci_low_pct": tts[1], "ci_high_pct": tts[2],
            "npc_change_pct": npc[0], "npc_ci_low_pct": npc[1], "npc_ci_high_pct": npc[2],
            "search_tts_system_change_pct": paired_change(search_rows, base_rows, "tts_system")[0],
            "candidates": 1 + len(others), "evaluations": done, "wall_s": round(time.perf_counter() - started, 1),
        }  # fmt: skip

    def factory_of(self, row: dict):
        """The controller a row of this study scored, rebuilt from the row (None: a bound)."""
        from dvs_rg.evaluation.methods import variant_policy

        sim = self.env_cfg.sim
        if "plan" in row:
            return PiecewisePlan(tuple(tuple(seg) for seg in row["plan"]), sim.window_begin, sim.window_end)
        if row.get("method") in VARIANTS:
            return variant_policy(row["method"], **row.get("gains", {}))
        return None

    def total_evaluations(self) -> int:
        b = self.budget
        tuned = sum(row.space is not None for row in headroom_rows().values())
        per_objective = (
            ("fixed" in self.kinds) * b.open_loop("fixed", self.lane_ids)
            + ("piecewise" in self.kinds) * b.open_loop("piecewise", self.lane_ids)
            + ("feedback" in self.kinds) * tuned * b.feedback
            + ("per_seed" in self.kinds) * b.per_seed_seeds * b.per_seed_evals
        )  # fmt: skip
        return per_objective * len(self.objectives)

    def baseline(self) -> dict:
        """No-VSL on the test seeds (mean and std of every metric): ``baseline.json``."""

        rows = self._run(None, self.test_seeds)
        record = {"scenario": self.name, "params": self.params, "seeds": len(rows)}
        for k in COLUMNS:
            values = np.array([r[k] for r in rows])
            record[k], record[f"{k}_std"] = float(values.mean()), float(values.std(ddof=1))
        atomic_write_text(self.folder / "baseline.json", json_text(record, indent=1))
        return record

    def run(self) -> list[dict]:
        """Every part of the study, resuming; the rows are written as each part ends."""
        from tqdm import tqdm

        rows_file = self.folder / "rows.json"
        rows: list[dict] = json.loads(rows_file.read_text()) if rows_file.exists() else []

        def keep(new: list[dict]) -> None:  # a part's rows replace that part's earlier rows
            before = {row_id(r): r for r in rows}
            for r in new:  # wall time adds up over the invocations that ran the part
                r["wall_s"] = round(r["wall_s"] + before.get(row_id(r), {}).get("wall_s", 0.0), 1)
            ids = {row_id(r) for r in new}
            rows[:] = sorted([r for r in rows if row_id(r) not in ids] + new, key=row_order)  # a rerun: the same order
            atomic_write_text(rows_file, json_text(rows, indent=1))

        self.baseline()
        self._bar = tqdm(
            total=self.total_evaluations(), desc=self.name, unit="plan", disable=not self.progress
        )
        try:
            for objective in self.objectives:
                for kind in self.kinds:
                    if kind in ("fixed", "piecewise"):
                        keep([self.open_loop(kind, objective)])
                    elif kind == "feedback":
                        keep(self.feedback(objective))
                    else:
                        keep([self.per_seed(objective, [r for r in rows if r["scenario"] == self.name])])
        finally:
            self._bar.close()
            self._bar = None
            self.episodes.close()
        return rows


def main(argv: list[str] | None = None) -> None:
    parser, args = parse(argv, __doc__)
    try:
        if args.jobs < 1:
            raise ConfigError(f"--jobs={args.jobs} is not allowed: a number >= 1")
        if len(args.test_seeds) < 2 or set(args.test_seeds) & set(args.val_seeds):
            raise ConfigError(f"--test-seeds={args.test_seeds} is not allowed: >= 2 seeds, none of them a "
                              f"validation seed {args.val_seeds}")  # fmt: skip
        budget = Budget(**{f.name: getattr(args, f.name) for f in fields(Budget)})
        presets = [scenario_preset(name, args.set) for name in args.scenario]
    except ConfigError as exc:
        parser.error(str(exc))
    if not args.summary_only:
        if not presets:
            parser.error("name at least one scenario preset (or --summary-only)")
        for label, sim, values in presets:
            study = Study(label, EnvConfig(sim=sim), values, args.out, budget, args.val_seeds, args.test_seeds,
                          tuple(args.objectives), tuple(args.kinds), args.jobs, not args.no_progress,
                          args.ray)  # fmt: skip
            try:
                if args.baseline_only:
                    study.baseline()
                    study.episodes.close()
                else:
                    study.run()
            except WorkerFailure as exc:  # one line: the finished episodes are in the cache
                sys.exit(f"error: {exc}; the finished episodes are kept in {study.folder / 'episodes.jsonl'}: "
                         "run the same command again to go on from there")  # fmt: skip
    rows = write_summary(args.out, [*args.val_seeds, *args.test_seeds])
    print(summary_markdown(rows))
    for row in rows:
        bar = meets_bar(row)
        if bar:
            print(f"{row['scenario']}: {row['kind']} {row.get('method', 'plan')} meets the {bar} bar")


if __name__ == "__main__":
    main()
