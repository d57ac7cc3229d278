"""Tune a training config on the validation seeds: ``python -m dvs_rg.tune SPACE [OVERRIDE...]``.

An Optuna study (TPE, SQLite: resumable) over Hydra's compose API. Each trial composes
``conf/config.yaml`` with the command's overrides and the trial's values, trains with
:func:`dvs_rg.training.train.run` into ``--out/trials/<values hash>``, and scores the run by its best
validation result (``logger.select``: e.g. the lowest validation ``tts_system``, on
``env.eval_demand_seeds``; the test seeds never enter). A study cut short continues where it
stopped: finished trials are kept, a trial that was running is retried with the same values
and its run resumes from its checkpoint.

SPACE is a YAML file (``conf/tune/*.yaml``) of ``KEY: {type: float|int|categorical, ...}``
(``low``/``high``/``log`` or ``choices``). Why not ``hydra/sweeper=optuna``: see docs/results/congested.md
("Tuning"); in short, hydra-optuna-sweeper 1.3 pins optuna < 3, and that optuna's SQLite
storage fails on SQLAlchemy 2, so its studies cannot be resumed.

The first trial is the composed config's own values (the defaults under the overrides),
so the study says whether it beats them. ``--episodes N`` gives every trial the same budget:
``algo.iterations`` is N over the episodes an iteration collects (``episodes_per_iteration``
x ``env.num_workers``), and ``logger.eval_every`` spaces ``--validations`` validations
over the run, so no trial is scored on more (noisy) validations than another.

``--training-seeds 0 1 2`` trains every trial once per training seed (``seed=k``, into
``--out/trials/<values hash>-seed<k>``) and scores it by the mean of their scores: one seed
per trial picks the values that were lucky on that seed, and a learner whose second seed
fails must not win (issue 20's confirmation: the one-seed study's best failed on seed 1).
A study keeps the training seeds it was started with.

Writes ``--out/study.db``, ``--out/trials.csv`` and ``--out/best.json`` (the chosen values).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import sys
from pathlib import Path

from omegaconf import OmegaConf

from dvs_rg.core import provenance
from dvs_rg.core.errors import ConfigError
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.stopping import stops_cleanly
from dvs_rg.training.archive import archive_run
from dvs_rg.training.checkpoint import CheckpointError

CONF = Path(__file__).resolve().parents[2] / "conf"
TYPES = ("float", "int", "categorical")


def load_space(path: Path) -> dict[str, dict]:
    """The search space of a YAML file, each entry checked."""
    if not path.is_file():
        raise ConfigError(
            f"search space {str(path)!r} does not exist: give a YAML file such as conf/tune/ppo.yaml"
        )
    space = OmegaConf.to_container(OmegaConf.load(path))
    if not isinstance(space, dict) or not space:
        raise ConfigError(f"{path}: expected a mapping of KEY: {{type: ..., ...}}")
    for key, spec in space.items():
        kind = spec.get("type") if isinstance(spec, dict) else None
        if kind not in TYPES:
            raise ConfigError(f"{path}: {key}.type={kind!r} is not allowed: one of {TYPES}")
        if kind == "categorical" and not spec.get("choices"):
            raise ConfigError(f"{path}: {key} needs a non-empty choices list")
        if kind != "categorical" and not (spec.get("low") is not None and spec.get("high", -1) > spec["low"]):
            raise ConfigError(
                f"{path}: {key} needs low < high, got {spec.get('low')!r}, {spec.get('high')!r}"
            )
    return space


def suggest(trial, space: dict[str, dict]) -> dict:
    """The trial's value for each key of ``space``."""
    values = {}
    for key, spec in space.items():
        if spec["type"] == "float":
            values[key] = trial.suggest_float(key, spec["low"], spec["high"], log=spec.get("log", False))
        elif spec["type"] == "int":
            values[key] = trial.suggest_int(key, spec["low"], spec["high"], log=spec.get("log", False))
        else:
            values[key] = trial.suggest_categorical(key, spec["choices"])
    return values


def trial_folder(out: Path, values: dict, seed: int | None = None) -> Path:
    """A trial's run folder, named by its values (and its training seed when the study has
    several): a retried trial finds its checkpoint."""
    digest = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:12]
    return out / "trials" / (digest if seed is None else f"{digest}-seed{seed}")


def score_trial(overrides: list[str], values: dict, out: Path, training_seeds: tuple[int, ...] | None,
                episodes: int | None, validations: int) -> tuple[float, dict[int, float]]:  # fmt: skip
    """The trial's score, the mean over its training seeds (the config's seed when None), and
    each seed's score; each finished run is archived."""
    if training_seeds is None:
        runs = [(None, overrides, trial_folder(out, values))]
    else:
        runs = [(k, [*overrides, f"seed={k}"], trial_folder(out, values, k)) for k in training_seeds]
    scores = {}
    for seed, items, folder in runs:
        scores[seed] = train_and_score(items, values, folder, episodes, validations)
        if (folder / "checkpoint.pt").is_file():  # the finished run, small enough to commit
            archive_run(folder)
    return sum(scores.values()) / len(scores), scores


def _compose(items: list[str]):
    from hydra import compose, initialize_config_dir

    from dvs_rg.config.schemas import register_configs

    register_configs()
    with initialize_config_dir(str(CONF), version_base="1.3"):
        return compose("config", overrides=items)


def budget_overrides(cfg, episodes: int | None, validations: int) -> list[str]:
    """``algo.iterations`` and ``logger.eval_every`` that give ``episodes`` training episodes
    and ``validations`` validations, whatever the trial's episodes per iteration."""
    if episodes is None:
        return []
    per_iteration = cfg.algo.episodes_per_iteration * cfg.env.num_workers
    iterations = episodes // per_iteration
    if iterations < validations:
        raise ConfigError(
            f"--episodes={episodes} gives {iterations} iterations of {per_iteration} episodes, fewer "
            f"than --validations={validations}: give at least {validations * per_iteration}"
        )
    return [f"algo.iterations={iterations}", f"logger.eval_every={iterations // validations}"]


def default_values(overrides: list[str], space: dict[str, dict], cfg=None) -> dict | None:
    """The composed config's value (``cfg``'s, when given) of every key of ``space``, or None
    where one lies outside."""
    cfg = _compose([*overrides, "out_dir=/tmp/unused"]) if cfg is None else cfg
    values = {}
    for key, spec in space.items():
        value = OmegaConf.select(cfg, key)
        inside = value in spec["choices"] if spec["type"] == "categorical" else spec["low"] <= value <= spec["high"]
        if not inside:
            return None
        values[key] = value
    return values


def train_and_score(overrides: list[str], values: dict, folder: Path, episodes: int | None = None,
                    validations: int = 3) -> float:  # fmt: skip
    """Train with ``overrides`` and ``values`` into ``folder``; the best validation score,
    higher is better (``logger.select``)."""
    from dvs_rg.config.schemas import to_dataclass
    from dvs_rg.training.train import run
    from dvs_rg.training.validation import validation_score

    items = [*overrides, *(f"{k}={v}" for k, v in values.items()), f"out_dir={folder}", "resume=auto",
             "logger.progress=false"]  # fmt: skip
    cfg = _compose(items)
    if episodes is not None:
        cfg = _compose([*items, *budget_overrides(cfg, episodes, validations)])
    typed = to_dataclass(cfg)
    run(cfg)
    history = json.loads((folder / "history.json").read_text())
    return max(validation_score(r["eval"], typed.logger.select) for r in history if "eval" in r)


def study(space_file: Path, overrides: list[str], out: Path, trials: int, seed: int,
          episodes: int | None = None, validations: int = 3,
          training_seeds: tuple[int, ...] | None = None) -> dict:  # fmt: skip
    """Run the study to ``trials`` finished trials, the first on the defaults; write its table
    and best values. ``training_seeds``: train each trial on each and score it by the mean."""
    import optuna

    space = load_space(space_file)
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{(out / 'study.db').resolve()}"
    study = optuna.create_study(study_name="tune", storage=storage, load_if_exists=True, direction="maximize")
    # the sampler's seed moves on with the trials so far: a resumed study draws new values
    study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.trials))
    seeds = list(training_seeds) if training_seeds is not None else None
    base = _compose([*overrides, "out_dir=/tmp/unused"])  # composed once: 0.3 s a composition
    own, validation = default_values(overrides, space, base), list(base.env.eval_demand_seeds)
    if not (out / provenance.RECORD).is_file():  # a study stopped in its first trial still has its record
        provenance.write(out, seeds=validation, trials=0, trials_planned=trials)
    if not study.trials:
        study.set_user_attr("training_seeds", seeds)
    elif study.user_attrs.get("training_seeds") != seeds:
        raise ConfigError(
            f"--training-seeds {seeds} is not allowed for the study in {out}: it was started with "
            f"{study.user_attrs.get('training_seeds')} (another study needs another --out)"
        )
    if not study.trials and own is not None:
        study.enqueue_trial(own, user_attrs={"defaults": True})
    for stale in [t for t in study.trials if t.state == optuna.trial.TrialState.RUNNING]:
        # the process that ran it was stopped: mark it failed, retry its values (its run resumes)
        study.tell(stale.number, state=optuna.trial.TrialState.FAIL)
        study.enqueue_trial(stale.params, user_attrs=stale.user_attrs)  # the defaults stay the defaults
    complete = optuna.trial.TrialState.COMPLETE
    while (done := sum(t.state == complete for t in study.trials)) < trials:
        trial = study.ask()
        values = suggest(trial, space)
        print(f"[dvs_rg.tune] trial {done + 1}/{trials}: {values} -> {trial_folder(out, values)}"
              + (f" (training seeds {seeds})" if seeds else ""), flush=True)  # fmt: skip
        value, scores = score_trial(overrides, values, out, training_seeds, episodes, validations)
        if training_seeds is not None:
            trial.set_user_attr("scores", {str(k): v for k, v in scores.items()})
        study.tell(trial, value)
        write_summary(study, out, space_file, overrides, episodes, validations, trials, own, validation)
    return write_summary(study, out, space_file, overrides, episodes, validations, trials, own, validation)


def write_summary(study, out: Path, space_file: Path, overrides: list[str], episodes: int | None,
                  validations: int, trials: int, own: dict | None, validation: list[int]) -> dict:  # fmt: skip
    """``best.json`` and ``trials.csv`` of the trials finished so far (after each one, so a
    study cut short shows where it stands); ``own``: the defaults' values, ``validation``: the
    validation seeds."""
    import optuna

    finished = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    best = max(finished, key=lambda t: t.value)
    for t in finished:  # the mark, also where a stopped first trial's retry lost it (before the fix)
        t.user_attrs["defaults"] = bool(t.user_attrs.get("defaults")) or t.params == own
    defaults = [t for t in finished if t.user_attrs["defaults"]]
    result = {"space": str(space_file), "overrides": overrides, "episodes": episodes,
              "validations": validations, "trials": len(finished), "trials_planned": trials,
              "training_seeds": study.user_attrs.get("training_seeds"),
              "best_scores": best.user_attrs.get("scores"),
              "best_value": best.value, "best": best.params,
              "best_is_defaults": bool(best.user_attrs.get("defaults")),
              "defaults_value": defaults[0].value if defaults else None,
              "defaults": defaults[0].params if defaults else None}  # fmt: skip
    atomic_write_text(out / "best.json", json_text(result, indent=1))
    atomic_write_text(out / "trials.csv", _table(finished, list(load_space(space_file))))
    provenance.write(out, seeds=validation, trials=len(finished), trials_planned=trials)
    return result


def _table(trials: list, keys: list[str]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    seeds = sorted({k for t in trials for k in t.user_attrs.get("scores", {})}, key=int)
    writer.writerow(["trial", "value", *(f"seed{k}" for k in seeds), "defaults", *keys])
    for t in trials:
        scores = t.user_attrs.get("scores", {})
        writer.writerow([t.number, t.value, *(scores.get(k) for k in seeds), bool(t.user_attrs.get("defaults")),
                         *(t.params.get(k) for k in keys)])  # fmt: skip
    return buffer.getvalue()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.tune", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("space", type=Path, help="search space YAML (conf/tune/*.yaml)")
    parser.add_argument(
        "overrides", nargs="*", help="Hydra overrides for every trial, e.g. +experiment=rg_congested"
    )
    parser.add_argument("--out", type=Path, required=True, help="study folder (study.db, trials/, best.json)")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    parser.add_argument("--episodes", type=int, default=None,
                        help="training episodes per trial (sets algo.iterations); default: the config's")
    parser.add_argument("--validations", type=int, default=3,
                        help="validations per trial with --episodes (sets logger.eval_every)")  # fmt: skip
    parser.add_argument("--training-seeds", type=int, nargs="+", default=None, metavar="K",
                        help="train each trial once per seed and score it by the mean (default: the config's seed)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error(f"--trials={args.trials} is not allowed: a number >= 1")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes={args.episodes} is not allowed: a number >= 1")
    if args.validations < 1:
        parser.error(f"--validations={args.validations} is not allowed: a number >= 1")
    if any(o.startswith(("out_dir=", "resume=", "hydra.")) for o in args.overrides):
        parser.error("out_dir=, resume= and hydra.* are set per trial by the study: leave them out")
    seeds = args.training_seeds
    if seeds is not None:
        if any(o.startswith("seed=") for o in args.overrides):
            parser.error("seed= and --training-seeds both set the training seed: give one of them")
        if len(set(seeds)) != len(seeds) or min(seeds) < 0:
            parser.error(f"--training-seeds {seeds} is not allowed: distinct whole numbers >= 0")
    try:
        with stops_cleanly(f"{args.out} keeps its finished trials and the running trial's last checkpoint; "
                           "the same command goes on from there"):  # fmt: skip
            result = study(args.space, args.overrides, args.out, args.trials, args.seed, args.episodes,
                           args.validations, None if seeds is None else tuple(seeds))  # fmt: skip
    except (ConfigError, CheckpointError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    print(json_text(result, indent=1))


if __name__ == "__main__":
    main()
