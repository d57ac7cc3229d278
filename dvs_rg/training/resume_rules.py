"""What a resume may change: a run is its experiment, seed and smoke; its other settings
change only with ``resume_with_changes=true``, but for the budget, the logging cadence and
the fault handling (:data:`RESUMABLE`)."""

from __future__ import annotations

import dataclasses
import json

from dvs_rg.config.schemas import TrainConfig
from dvs_rg.core.errors import ConfigError

#: What a run is: resuming it under another experiment, seed or smoke is refused.
IDENTITY = ("experiment", "seed", "smoke")


#: What a resume may always change: the budget, the logging cadence, the fault handling.
RESUMABLE = frozenset(
    {"resume", "resume_with_changes", "out_dir", "algo.iterations", "logger.progress", "logger.eval_every",
     "logger.eval_jobs", "logger.checkpoint_every", "env.pipe_timeout", "env.max_worker_restarts",
     "env.ray_address"}
)  # fmt: skip


def flat_config(values: dict, prefix: str = "") -> dict:
    """``{"algo": {"lr": 1}}`` as ``{"algo.lr": 1}``; tuples as lists."""
    flat: dict = {}
    for key, value in values.items():
        if isinstance(value, dict):
            flat.update(flat_config(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = list(value) if isinstance(value, tuple) else value
    return flat


def _value(value: object) -> str:
    """A value as an override writes it: ``true``, ``null``, ``[64, 64]``, ``rg``."""
    return value if isinstance(value, str) else json.dumps(value, default=str)


def _override(key: str, value: object) -> str:
    return f"+experiment={value}" if key == "experiment" else f"{key}={_value(value)}"


def check_resume(where: str, saved: dict, cfg: TrainConfig) -> list[str]:
    """Refuse (:class:`ConfigError`) to resume the run whose saved config is ``saved`` with
    ``cfg`` unless it is the same run: the same experiment, seed and smoke, always, and the
    same settings but for :data:`RESUMABLE` ones unless ``cfg.resume_with_changes``. A key
    that the run's config lacks (it predates the key) counts as its default. Returns the
    changed settings (``key=new (the run: old)``) that ``resume_with_changes`` let through."""
    here = flat_config(dataclasses.asdict(cfg))
    defaults = flat_config(
        dataclasses.asdict(TrainConfig(out_dir="", algo=type(cfg.algo)(name=cfg.algo.name)))
    )
    then = {**defaults, **flat_config(saved)}
    other = [k for k in IDENTITY if then.get(k) != here[k]]
    if other:
        differs = ", ".join(
            f"{_override(k, then.get(k))} (this command: {_override(k, here[k])})" for k in other
        )
        same = " ".join(_override(k, then.get(k)) for k in IDENTITY)
        raise ConfigError(
            f"resume={where} is another run: it was started with {differs}; a run keeps its experiment, "
            f"seed and smoke: resume it with {same} resume={where}"
        )
    changed = [
        f"{k}={_value(v)} (the run: {_value(then[k]) if k in then else 'not set'})"
        for k, v in here.items()
        if k not in RESUMABLE and (k not in then or then[k] != v)
    ]
    if changed and not cfg.resume_with_changes:
        shown = ", ".join(changed[:6]) + (f" and {len(changed) - 6} more" if len(changed) > 6 else "")
        raise ConfigError(
            f"resume={where}: this command changes the run's settings: {shown}; drop those overrides to "
            "resume the run as it was, or add resume_with_changes=true to go on with this command's"
        )
    return changed


def task_overrides() -> list[str]:
    """The command line's overrides (without ``resume=``), for the resume hint."""
    try:
        from hydra.core.hydra_config import HydraConfig

        return [o for o in HydraConfig.get().overrides.task if not o.startswith("resume=")]
    except ValueError:  # not under @hydra.main
        return []


def hparams(raw: dict) -> dict:
    """The config as TensorBoard hparams: flat keys, plain values, others as text."""
    return {
        k: v if isinstance(v, int | float | str | bool) else str(v)
        for k, v in flat_config(raw).items()
        if v is not None
    }
