"""How much can any controller gain on a scenario? Open-loop plans and feedback, searched.

``python -m dvs_rg.headroom SCENARIO [--set KEY=VALUE ...] --out benchmarks/results/headroom``

``SCENARIO`` is a preset of ``conf/scenario/`` (or a YAML path); ``--set`` changes one of
its simulation values. For that scenario the study

- fits open-loop limit plans on the validation seeds with a search that covers the whole
  box (:func:`dvs_rg.search.box_search`: every corner, a Sobol design, then CMA-ES from the
  best point): ``fixed`` (one limit per controlled lane all window long) and ``piecewise``
  (``--segments`` equal time segments, one limit per lane each);
- tunes the feedback controllers that do not learn on the validation seeds: MTFC
  (uniform and lane-differentiated) by CMA-ES on their gains and target; DVS-Rule as it is;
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

import argparse
import hashlib
import json
import time
import warnings
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDictBase

from dvs_rg.config import EnvConfig
from dvs_rg.distributed import TaskRunner
from dvs_rg.errors import ConfigError, check
from dvs_rg.files import atomic_write_text
from dvs_rg.metric_registry import COLUMNS, METRICS
from dvs_rg.paired import ci_half_width
from dvs_rg.seeds import HEADROOM_VALIDATION, STUDY_TEST
from dvs_rg.sim.config import SimConfig

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "conf" / "scenario"
KINDS = ("fixed", "piecewise", "feedback", "per_seed")
OBJECTIVES = ("efficiency", "safety")
#: Weight of a TTS increase in the safety objective (NPC change + w · max(0, TTS change)).
SAFETY_TTS_WEIGHT = 4.0
#: The defaults (6 validation seeds and the :class:`Budget`) keep a study of both objectives
#: under an hour a scenario on 2 cores: about 800 episodes of 3-5 s in 2 processes.
VAL_SEEDS = HEADROOM_VALIDATION
TEST_SEEDS = STUDY_TEST


# -- plans and controllers as picklable policy factories --------------------------------------
@dataclass(frozen=True)
class PiecewisePlan:
    """Limits ``[segment][lane]`` (m/s), each segment an equal share of the window.
    Called with the environment, returns its policy (which reads the observation's time)."""

    limits: tuple[tuple[float, ...], ...]
    begin: int
    end: int

    def segment(self, t: int) -> int:
        s = len(self.limits)
        return min(s - 1, max(0, (t - self.begin) * s // (self.end - self.begin)))

    def __call__(self, env):
        spec = env.full_action_spec_unbatched["action"]
        check(all(len(seg) == spec.shape[-1] for seg in self.limits), "plan", self.limits,
              f"{spec.shape[-1]} limits per segment, one per controlled lane")  # fmt: skip
        table = torch.tensor(self.limits, dtype=spec.dtype)

        def policy(td: TensorDictBase) -> TensorDictBase:
            t = int(td["time"].reshape(-1)[0])
            td["action"] = table[self.segment(t)].expand(*td.batch_size, table.shape[-1]).clone()
            return td

        return policy


def describe(factory) -> str:
    """A stable text for a controller: a function by its name, an object by its repr."""
    if factory is None:
        return "no_vsl"
    if hasattr(factory, "config"):  # a factory holding a config dataclass (mtfc_policy)
        return f"{type(factory).__name__}({factory.config!r})"
    if callable(factory) and hasattr(factory, "__qualname__"):
        # a factory's name where it was first defined (the committed caches are keyed by it)
        return getattr(factory, "cache_name", f"{factory.__module__}.{factory.__qualname__}")
    return repr(factory)


# -- episodes: a pool of SUMO processes and a cache on disk ------------------------------------
def _episode(task: tuple) -> dict:
    """One episode's row (evaluate's picklable unit of work, without faults or speeds)."""
    from dvs_rg.runner import run_episode

    factory, env_cfg, seed = task
    return run_episode((factory, env_cfg, seed, None))[0]


class Episodes:
    """Episode results by (controller, scenario, seed), computed in ``jobs`` processes and
    appended to ``path`` one JSON line each (an :class:`~dvs_rg.journal.EpisodeJournal`
    without lane speeds; a torn last line is ignored on reading)."""

    def __init__(self, path: Path, jobs: int, ray: str | None = None) -> None:
        from dvs_rg.journal import EpisodeJournal

        self.path = path
        self.jobs = jobs
        self.ray = ray
        self.journal = EpisodeJournal(path)
        self.computed = 0
        self._runner = TaskRunner(jobs, ray)  # its process pool is kept across calls

    @property
    def done(self) -> dict:
        """The cached episodes by key."""
        return self.journal.done

    @staticmethod
    def key(factory, env_cfg: EnvConfig, seed: int) -> str:
        text = f"{describe(factory)}|{env_cfg.sim!r}|{env_cfg.action_step}|{seed}"
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def run(self, factory, env_cfg: EnvConfig, seeds: list[int]) -> list[dict]:
        keys = [self.key(factory, env_cfg, s) for s in seeds]
        todo = [(k, s) for k, s in zip(keys, seeds, strict=True) if k not in self.done]
        if todo:
            rows = self._runner.map(_episode, [(factory, env_cfg, s) for _, s in todo])
            for (k, _), row in zip(todo, rows, strict=True):
                self.journal.add(k, row)
            self.computed += len(todo)
        return [self.done[k][0] for k in keys]

    def close(self) -> None:
        self._runner.close()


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
class Budget:
    """Evaluations per search (each on every validation seed) and the sizes of the study.

    An open-loop search (:func:`dvs_rg.search.box_search`) evaluates every corner of the
    box (``corners=1``: 2^lanes plans; a piecewise plan holds each lane's corner over its
    segments), then ``*_sobol`` space-filling plans, then ``fixed``/``piecewise`` CMA-ES
    plans from the best so far."""

    fixed: int = 24
    fixed_sobol: int = 16
    piecewise: int = 32
    piecewise_sobol: int = 32
    corners: int = 1
    feedback: int = 8
    per_seed_seeds: int = 2
    per_seed_evals: int = 8
    segments: int = 4

    def __post_init__(self) -> None:
        for f in fields(self):
            low = 0 if f.name in ("fixed_sobol", "piecewise_sobol", "corners") else 1
            check(
                getattr(self, f.name) >= low,
                f"--{f.name.replace('_', '-')}",
                getattr(self, f.name),
                f"a number >= {low}",
            )
        check(self.corners in (0, 1), "--corners", self.corners, "1 (every corner of the box first) or 0")
        check(self.segments <= 16, "--segments", self.segments, "a number in [1, 16]")

    def open_loop(self, kind: str, lanes: int) -> int:
        """The evaluations of one open-loop search over ``lanes`` controlled lanes."""
        sobol, cma = (self.fixed_sobol, self.fixed) if kind == "fixed" else (self.piecewise_sobol, self.piecewise)
        return self.corners * 2**lanes + sobol + cma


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
        from dvs_rg.sim.session import controlled_lanes, scenario_layout

        self.lanes = len(controlled_lanes(self.env_cfg.sim))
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
        (:func:`dvs_rg.search.box_search`); its plan scored on the test seeds. Every episode
        comes from the cache when the search is rerun (its points depend on its seed only)."""
        from dvs_rg.search import box_search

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
        lanes = [[s * self.lanes + j for s in range(segments)] for j in range(self.lanes)]  # a lane's segments
        result = box_search(score, [sim.v_min] * n, [sim.v_max] * n, sobol=sobol, cmaes=cma, corner_groups=lanes,
                            seed=0, use_corners=bool(b.corners))  # fmt: skip
        plan = self._plan([float(v) for v in result.best], segments)
        return self._score(kind, objective, plan, result.evaluations, started,
                           {"plan": [list(s) for s in plan.limits], "search": result.stage_counts(),
                            "validation_objective": result.value})  # fmt: skip

    def feedback(self, objective: str) -> list[dict]:
        from dvs_rg.algorithms.mtfc import MtfcConfig
        from dvs_rg.methods import mtfc_policy, rule_policy

        rows: list[dict] = []
        if self.env_cfg.sim.controlled_areas:  # DVS-Rule and MTFC set the DSA lanes only
            return rows
        started = time.perf_counter()
        rows.append(self._score("feedback", objective, rule_policy, 0, started, {"method": "rule"}))
        for variant in ("uniform", "lanes"):
            started = time.perf_counter()
            default = MtfcConfig(variant=variant)
            space = {
                "occupancy_target": (0.05, 0.5),
                "k_p": (0.0, 10.0),
                "k_i": (0.01, 5.0),
                "b_min": (0.0, 0.9),
            }
            x0 = {k: float(min(max(getattr(default, k), lo), hi)) for k, (lo, hi) in space.items()}

            def build(p, variant=variant):
                return mtfc_policy(replace(MtfcConfig(variant=variant), **p))

            params, _, done = self._search(f"mtfc_{variant}-{objective}", space, x0, build, self.val_seeds,
                                           self.budget.feedback, objective)  # fmt: skip
            rows.append(self._score("feedback", objective, build(params), done, started,
                                    {"method": f"mtfc_{variant}", "gains": params}))  # fmt: skip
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
        from dvs_rg.algorithms.mtfc import MtfcConfig
        from dvs_rg.methods import mtfc_policy, rule_policy

        sim = self.env_cfg.sim
        if "plan" in row:
            return PiecewisePlan(tuple(tuple(seg) for seg in row["plan"]), sim.window_begin, sim.window_end)
        if row.get("method") == "rule":
            return rule_policy
        if str(row.get("method", "")).startswith("mtfc_"):
            return mtfc_policy(replace(MtfcConfig(variant=row["method"][5:]), **row["gains"]))
        return None

    def total_evaluations(self) -> int:
        b = self.budget
        per_objective = (
            ("fixed" in self.kinds) * b.open_loop("fixed", self.lanes)
            + ("piecewise" in self.kinds) * b.open_loop("piecewise", self.lanes)
            + ("feedback" in self.kinds) * 2 * b.feedback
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
        atomic_write_text(self.folder / "baseline.json", json.dumps(record, indent=1))
        return record

    def run(self) -> list[dict]:
        """Every part of the study, resuming; the rows are written as each part ends."""
        from tqdm import tqdm

        rows_file = self.folder / "rows.json"
        rows: list[dict] = json.loads(rows_file.read_text()) if rows_file.exists() else []

        def keep(new: list[dict]) -> None:  # a part's rows replace that part's earlier rows
            before = {_row_id(r): r for r in rows}
            for r in new:  # wall time adds up over the invocations that ran the part
                r["wall_s"] = round(r["wall_s"] + before.get(_row_id(r), {}).get("wall_s", 0.0), 1)
            ids = {_row_id(r) for r in new}
            rows[:] = [r for r in rows if _row_id(r) not in ids] + new
            atomic_write_text(rows_file, json.dumps(rows, indent=1))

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


# -- scenarios and the summary -----------------------------------------------------------------
def scenario_preset(name: str, overrides: list[str] = ()) -> tuple[str, SimConfig, dict]:
    """The preset ``conf/scenario/NAME.yaml`` (or a YAML path) with ``KEY=VALUE`` overrides:
    its label, its simulation config and the values it sets."""
    path = Path(name) if name.endswith((".yaml", ".yml")) else SCENARIO_DIR / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
        raise ConfigError(f"scenario {name!r} is not allowed: known presets are {known} (or a .yaml path)")
    values = dict(OmegaConf.to_container(OmegaConf.load(path)))
    allowed = sorted(f.name for f in fields(SimConfig))
    label = path.stem
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or key not in allowed:
            raise ConfigError(f"--set {item!r} is not allowed: KEY=VALUE with KEY one of {allowed}")
        values[key] = _typed_value(text)
        label += f"@{key}={text}"
    for key in values:
        if key not in allowed:
            raise ConfigError(f"{path}: unknown simulation parameter {key!r}: allowed keys are {allowed}")
    merged = OmegaConf.merge(OmegaConf.structured(SimConfig), values)
    sim: SimConfig = OmegaConf.to_object(merged)
    return label, sim, values


def _typed_value(text: str):
    import yaml

    return yaml.safe_load(text)


def _row_id(row: dict) -> tuple:
    return row["kind"], row["objective"], row.get("method")


def write_summary(out: Path) -> list[dict]:
    """Gather ``OUT/*/rows.json`` into ``summary.json``, ``summary.md`` and ``headroom.png``."""
    rows = []
    for path in sorted(out.glob("*/rows.json")):
        rows += json.loads(path.read_text())
    baselines = [json.loads(p.read_text()) for p in sorted(out.glob("*/baseline.json"))]
    atomic_write_text(out / "summary.json", json.dumps(rows, indent=1))
    atomic_write_text(out / "baselines.json", json.dumps(baselines, indent=1))
    text = summary_markdown(rows)
    if baselines:
        text += "\nNo-VSL on the test seeds (mean ± std):\n\n" + baseline_markdown(baselines)
    atomic_write_text(out / "summary.md", text)
    if rows:
        from dvs_rg.figures import headroom_figure

        headroom_figure(rows, out / "headroom.png")
    return rows


def _ci(low: float | None, high: float | None) -> str:
    return "[-]" if low is None else f"[{low:+.1f}, {high:+.1f}]"


def summary_markdown(rows: list[dict]) -> str:
    head = ("| scenario | kind | controller | objective | seeds | tts_system change [95 % CI] | "
            "NPC change [95 % CI] | trips change | evaluations | wall (min) |")  # fmt: skip
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        who = r.get("method", "plan" if r["kind"] != "per_seed" else "plan per seed")
        trips = f"{r['trips_change_pct']:+.1f} %" if "trips_change_pct" in r else "-"
        lines.append(
            f"| {r['scenario']} | {r['kind']} | {who} | {r['objective']} | {r['seeds']} | "
            f"{r['tts_system_change_pct']:+.1f} % {_ci(r['ci_low_pct'], r['ci_high_pct'])} | "
            f"{r['npc_change_pct']:+.1f} % {_ci(r['npc_ci_low_pct'], r['npc_ci_high_pct'])} | "
            f"{trips} | {r['evaluations']} | {r['wall_s'] / 60:.1f} |"
        )
    return "\n".join(lines) + "\n"


BASELINE_COLUMNS = tuple((k, METRICS[k].titled) for k in ("tts_system", "trips", "tst_paper", "tst", "awt", "npc", "backlog"))


def baseline_markdown(baselines: list[dict]) -> str:
    head = "| scenario | seeds | " + " | ".join(label for _, label in BASELINE_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(BASELINE_COLUMNS) + 2)]
    for b in baselines:
        cells = [f"{b[k]:.1f} ± {b[k + '_std']:.1f}" for k, _ in BASELINE_COLUMNS]
        lines.append(f"| {b['scenario']} | {b['seeds']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def meets_bar(row: dict) -> str | None:
    """Which kind of headroom a row shows with its CI excluding zero, if any (issue bar):
    efficiency ≥ 5 % TTS saved, or safety ≥ 10 % NPC cut with TTS not significantly worse."""
    if row["kind"] == "per_seed" or row["ci_high_pct"] is None:
        return None
    if row["ci_high_pct"] < 0 and row["tts_system_change_pct"] <= -5:
        return "efficiency"
    if row["npc_ci_high_pct"] < 0 and row["npc_change_pct"] <= -10 and row["ci_low_pct"] <= 0:
        return "safety"
    return None


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.headroom", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("scenario", nargs="*", help="presets of conf/scenario/ (or YAML paths)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a simulation value of the preset (SimConfig field); repeatable")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/headroom"))
    parser.add_argument("--jobs", type=int, default=2, help="SUMO processes")
    parser.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                        help="run the episodes as Ray tasks (local instance, or the cluster at ADDRESS)")  # fmt: skip
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--objectives", nargs="+", default=list(OBJECTIVES), choices=OBJECTIVES)
    parser.add_argument("--val-seeds", type=int, nargs="+", default=list(VAL_SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(TEST_SEEDS))
    for f in fields(Budget):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=int, default=f.default,
                            help=f"budget: {f.name} (default {f.default})")  # fmt: skip
    parser.add_argument("--summary-only", action="store_true", help="only gather OUT/*/rows.json")
    parser.add_argument("--baseline-only", action="store_true",
                        help="only No-VSL on the test seeds of each preset (OUT/PRESET/baseline.json)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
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
            if args.baseline_only:
                study.baseline()
                study.episodes.close()
            else:
                study.run()
    rows = write_summary(args.out)
    print(summary_markdown(rows))
    for row in rows:
        bar = meets_bar(row)
        if bar:
            print(f"{row['scenario']}: {row['kind']} {row.get('method', 'plan')} meets the {bar} bar")


if __name__ == "__main__":
    main()
