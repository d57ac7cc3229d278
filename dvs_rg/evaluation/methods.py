"""Methods: what each evaluated controller is, and where its policy comes from.

A method is ``(name, experiment, policy, env_cfg)``: a trained run (its ``best.pt`` or
last checkpoint), a shared policy file (``policy.pt``), or a controller that does not learn
(a factory called with the environment: :func:`rule_policy`, :class:`mtfc_policy`). Every
file is checked against this scenario before SUMO starts.
"""

from __future__ import annotations

from dataclasses import asdict, replace
from functools import partial
from pathlib import Path
from typing import NamedTuple

from omegaconf import OmegaConf
from torchrl.envs import EnvBase

from dvs_rg.algorithms.mtfc import MtfcConfig
from dvs_rg.algorithms.registry import build_eval_actor, make_controller
from dvs_rg.algorithms.rule import RuleConfig
from dvs_rg.config import controllers
from dvs_rg.config.controllers import CONTROLLERS, VARIANTS
from dvs_rg.config.schemas import EnvConfig, ModelConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.merge_env import lane_adjacency
from dvs_rg.evaluation.evaluate_cli import CHECKPOINTS
from dvs_rg.rollout.runner import episode_env
from dvs_rg.training.archive import ACTOR_IN
from dvs_rg.training.checkpoint import BEST, CheckpointError, load_checkpoint
from dvs_rg.training.policy import check_fingerprint, fingerprint, load_policy


class Method(NamedTuple):
    """An evaluated method: its name (a run's is ``<experiment>_seed<k>``), its experiment,
    its policy (a module run deterministically, a factory called with the environment, or
    None for no control) and the environment config it runs in."""

    name: str
    experiment: str
    policy: object
    env_cfg: EnvConfig


#: Where the controller factories were first defined: the episode caches (the headroom
#: study's, evaluate's journal) name a factory by it, so the committed caches stay valid.
CACHE_MODULE = "dvs_rg.evaluate"


def typed_section(schema, values: dict):
    """``values`` (a run's saved config section) as ``schema``, defaults for newer keys."""
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), values))


def policy_file(run_dir: Path, checkpoint: str = "best") -> Path:
    """The file ``checkpoint`` reads in ``run_dir``: ``best.pt`` (the policy of the best
    validation score, ``logger.select``) when asked for and present, else ``checkpoint.pt`` (the last)."""
    if checkpoint not in CHECKPOINTS:
        raise ConfigError(f"checkpoint={checkpoint!r} is not allowed: one of {CHECKPOINTS}")
    best = Path(run_dir) / BEST
    return best if checkpoint == "best" and best.exists() else Path(run_dir) / "checkpoint.pt"


def load_run(run_dir: Path, checkpoint: str = "best") -> Method:
    """A trained run's name, experiment, deterministic policy and environment config;
    ``checkpoint`` picks its policy (:func:`policy_file`)."""
    state = load_checkpoint(policy_file(run_dir, checkpoint))
    if state.get(ACTOR_IN):  # archived: the one copy of its selected actor is its policy file
        if checkpoint != "best":
            raise ConfigError(f"checkpoint={checkpoint!r} is not allowed for {run_dir}: the run was archived "
                              f"(python -m dvs_rg.archive) and keeps only its selected policy ({state[ACTOR_IN]}); "
                              "use the best")  # fmt: skip
        saved = load_policy(Path(run_dir) / state[ACTOR_IN])
        return _method(saved["config"], saved["actor"], run_dir)
    return _method(state["config"], state["actor"], run_dir)


def check_policy(path: Path, road: str | None = None, any_road: bool = False) -> dict:
    """A policy file's contents, refused (:class:`CheckpointError`) unless the scenario
    that its config builds here (``road``: on that road instead) is the one it was trained on
    (name, lanes, network hash); ``any_road``: another road is let through on purpose where
    its lane counts fit the actor. The contents' env config is the road's it runs on."""
    state = load_policy(path)
    env_cfg: EnvConfig = typed_section(EnvConfig, state["config"]["env"])
    if road is not None:
        env_cfg = replace(env_cfg, sim=replace(env_cfg.sim, scenario=road))
        state["config"] = {**state["config"], "env": asdict(env_cfg)}
    check_fingerprint(path, state["fingerprint"], fingerprint(env_cfg.sim), any_road)
    if any_road:  # this road's lane graph, not the one the actor saved
        here = lane_adjacency(env_cfg.sim)
        state["actor"] = {k: here.to(v.dtype) if k.endswith("adjacency") else v for k, v in state["actor"].items()}
    return state


def load_policy_method(path: Path, road: str | None = None, any_road: bool = False) -> Method:
    """A policy file's name, experiment, deterministic policy and environment config, as
    :func:`load_run` gives them for a run; checked against this scenario (:func:`check_policy`;
    ``road``, ``any_road``: on another road)."""
    state = check_policy(path, road, any_road)
    return _method(state["config"], state["actor"], path)


def _method(raw: dict, actor_state: dict, source: Path) -> Method:
    """The method of a saved config and actor: ``(name, experiment, policy, env_cfg)``."""
    env_cfg: EnvConfig = typed_section(EnvConfig, raw["env"])
    model: ModelConfig = typed_section(ModelConfig, raw["model"])
    name = raw["algo"]["name"]
    if name in CONTROLLERS:
        # its settings: its algo section, or (saved before they moved there) a section of its name
        config = controllers.settings(name, raw.get(name) or raw["algo"])
        policy = None if name == "no_vsl" else partial(_controller, name, config)
        return Method(f"{raw['experiment']}_seed{raw['seed']}", raw["experiment"], policy, env_cfg)
    env = episode_env(spec_window(env_cfg), [0])
    try:
        actor = build_eval_actor(model, name, env, lane_adjacency(env_cfg.sim))
    finally:
        env.close()
    try:
        actor.load_state_dict(actor_state)
    except RuntimeError as exc:
        raise CheckpointError(f"{source}: the saved actor does not fit its config ({exc})") from None
    return Method(f"{raw['experiment']}_seed{raw['seed']}", raw["experiment"], actor, env_cfg)


def spec_window(env_cfg: EnvConfig) -> EnvConfig:
    """``env_cfg`` with a one-interval window: enough to read the specs without a long run.
    Its demand has no peak and no incident, whose times must lie in the window: the specs
    do not depend on the demand (a peak preset's run could not be evaluated before)."""
    sim = env_cfg.sim
    short = replace(sim, window_end=sim.window_begin + sim.control_interval, peak_level=None, incident_probability=0.0)
    return replace(env_cfg, sim=short)


def _controller(name: str, config, env: EnvBase):
    return make_controller(name, env, env.base_env.layout, config)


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
        return _controller("mtfc", self.config, env)


class controller_policy:  # noqa: N801 (used like rule_policy)
    """Controller ``name`` of :data:`~dvs_rg.config.controllers.CONTROLLERS` with
    ``config`` (None: its defaults) on ``env``'s layout and limits; picklable."""

    def __init__(self, name: str, config=None) -> None:
        self.name = name
        self.config = config

    def __call__(self, env: EnvBase):
        return make_controller(self.name, env, env.base_env.layout, config=self.config)


def variant_policy(variant: str, **settings):
    """The factory of a named controller variant (``rule``, ``mtfc_lanes``, ...; None for
    no control), its settings changed by ``settings`` (tuned gains)."""
    if variant not in VARIANTS:
        raise ConfigError(f"controller {variant!r} is not allowed: one of {sorted(VARIANTS)}")
    name, make = VARIANTS[variant]
    config = make()
    if config is not None and settings:
        config = replace(config, **settings)
    if name == "no_vsl":
        return None
    # DVS-Rule and MTFC keep their factories: the committed episode caches are keyed by them
    if name == "rule" and not settings:
        return rule_policy
    if name == "mtfc":
        return mtfc_policy(config)
    return controller_policy(name, config)


def saved_env(run_dirs: list[Path], policies: list[Path], checkpoint: str = "best") -> EnvConfig:
    """The environment that the controllers that do not learn share with these runs and
    policy files, read from their saved configs: every file is checked (policies against
    this scenario, :func:`check_policy`) before SUMO starts."""
    envs = []
    for run_dir in run_dirs:
        raw = load_checkpoint(policy_file(run_dir, checkpoint))["config"]
        envs.append(Method(f"{raw['experiment']}_seed{raw['seed']}", "", None, typed_section(EnvConfig, raw["env"])))
    for path in policies:
        try:
            raw = check_policy(path)["config"]
        except CheckpointError as exc:
            raise CheckpointError(f"--policy {path}: {exc}") from None
        envs.append(Method(str(path), "", None, typed_section(EnvConfig, raw["env"])))
    return baseline_env(envs)


def unique_names(runs: list[Method], run_dirs: list[Path]) -> list[Method]:
    """Runs that share a name (``rg_seed0`` of two sweeps) are named by their folders."""
    names = [r.name for r in runs]
    return [r._replace(name=str(d)) if names.count(r.name) > 1 else r for r, d in zip(runs, run_dirs, strict=True)]


def baseline_env(runs: list) -> EnvConfig:
    """The controllers that do not learn run on the runs' simulation, DSA lanes controlled."""
    if not runs:
        return EnvConfig()
    sims = [replace(r.env_cfg.sim, controlled_areas=None) for r in runs]
    if any(sim != sims[0] for sim in sims):
        first = asdict(sims[0])
        differs = []
        for r, sim in zip(runs[1:], sims[1:], strict=True):
            fields_ = {k: v for k, v in asdict(sim).items() if first[k] != v}
            if fields_:
                shown = ", ".join(f"{k}={v!r} (not {first[k]!r})" for k, v in fields_.items())
                differs.append(f"{r.name} has {shown}")
        raise CheckpointError(
            f"the runs simulate different scenarios and cannot share one table: against {runs[0].name}, "
            + "; ".join(differs)
        )
    return EnvConfig(sim=sims[0])


def find_run_dirs(paths: list[Path]) -> list[Path]:
    found = []
    for path in paths:
        found += sorted(p.parent for p in Path(path).rglob("checkpoint.pt"))
    return found


rule_policy.cache_name = f"{CACHE_MODULE}.rule_policy"
mtfc_policy.cache_name = f"{CACHE_MODULE}.mtfc_policy"
