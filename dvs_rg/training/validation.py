"""A run's validation: its deterministic policy on the validation seeds (``env.eval_demand_seeds``),
scored as one number for ``logger.select`` (which picks ``best.pt``)."""

from __future__ import annotations

import numpy as np

from dvs_rg.config.metric_registry import COLUMNS, SELECT
from dvs_rg.config.schemas import TrainConfig
from dvs_rg.core.distributed import TaskRunner
from dvs_rg.rollout.runner import run_all


def validate(policy, cfg: TrainConfig, runner: TaskRunner) -> dict[str, float]:
    """Mean return and metrics of the deterministic ``policy`` (None: no control) on the
    validation seeds, through the run's action path and without sensor faults, on
    ``runner`` (:func:`validation_runner`)."""
    return mean_scores(validation_rows(policy, cfg, runner))


def validation_rows(policy, cfg: TrainConfig, runner: TaskRunner) -> list[dict]:
    """:func:`validate`'s episode rows, one per validation seed in order."""
    methods = [("eval", "eval", policy, cfg.env)]
    return [row for row, _ in run_all(methods, cfg.env.eval_demand_seeds, None, runner=runner)]


def mean_scores(rows: list[dict]) -> dict[str, float]:
    """The mean of every metric over validation rows."""
    return {k: float(np.mean([r[k] for r in rows])) for k in COLUMNS}


def beats(candidate: list[float], best: list[float] | None, margin: float) -> bool:
    """Whether per-seed validation scores ``candidate`` (higher better, paired with ``best``
    seed by seed) beat ``best``: their mean paired gain exceeds ``margin`` standard errors of
    the differences (and is > 0). No best yet: True."""
    if best is None:
        return True
    if len(candidate) != len(best):
        raise ValueError(f"{len(candidate)} candidate scores against {len(best)} of the best: not paired")
    d = np.asarray(candidate, dtype=float) - np.asarray(best, dtype=float)
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else 0.0
    return float(d.mean()) > max(margin * se, 0.0)


def validation_runner(cfg: TrainConfig) -> TaskRunner:
    """Where a run's validation episodes go: ``logger.eval_jobs`` processes kept for the
    run (the SUMO workers idle meanwhile), or with ``env.collector=ray`` Ray tasks on the
    CPUs the run's idle worker actors hold. One job runs here, in every mode: Ray stops an
    idle task worker within a second while the actors hold the CPUs, so each validation
    would start a fresh one that imports torch again (15 s a validation on this machine)."""
    jobs = min(cfg.logger.eval_jobs, len(cfg.env.eval_demand_seeds))
    if cfg.env.collector == "ray" and jobs > 1:
        return TaskRunner(jobs, cfg.env.ray_address, cpus=0)
    return TaskRunner(jobs)


def validation_score(scores: dict, select: str) -> float:
    """A validation result as one number, higher better: ``scores[select]`` signed by
    :data:`~dvs_rg.config.metric_registry.SELECT` (``logger.select``)."""
    return SELECT[select] * scores[select]
