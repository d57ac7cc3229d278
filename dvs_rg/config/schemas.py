"""Hydra schemas: every config group is a dataclass, so a typo or a wrong type fails at
compose time with the key's name. ``conf/`` holds the YAML that fills them."""

from __future__ import annotations

import importlib.util
import os
import sys
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.experimental.callback import Callback
from omegaconf import MISSING, DictConfig, OmegaConf

from dvs_rg.config.algo_configs import (  # noqa: F401 (re-exported: one import for every schema)
    AlgoConfig,
    ControllerConfig,
    LearnerConfig,
    OffPolicyConfig,
    PPOConfig,
)
from dvs_rg.config.controllers import CONTROLLERS as CONTROLLER_SPECS
from dvs_rg.config.metric_registry import SELECT
from dvs_rg.config.seeds import DEMAND_POOL, TRAIN_VALIDATION
from dvs_rg.core.errors import ConfigError, check, check_out_dir
from dvs_rg.sim.config import SimConfig


def algo_schemas() -> dict[str, type[AlgoConfig]]:
    """Every ``algo.name`` and its schema: the learners, then the controllers that do not
    learn, read from the controller registry when asked (so a controller added with
    :func:`~dvs_rg.config.controllers.register` is one too)."""
    return {
        **{name: schema for schema in (PPOConfig, OffPolicyConfig) for name in schema.NAMES},
        **{name: spec.schema for name, spec in CONTROLLER_SPECS.items()},
    }


def schema_keys() -> dict[type, str]:
    """The ConfigStore name of each schema in the ``algo`` group (``conf/algo/*.yaml`` names it)."""
    return {schema: schema.SCHEMA for schema in dict.fromkeys(algo_schemas().values())}


def algo_config(name: str, **values: Any) -> AlgoConfig:
    """The schema of algorithm ``name`` with ``values`` (its defaults for the rest)."""
    schemas = algo_schemas()
    check(name in schemas, "algo.name", name, f"one of {tuple(schemas)}")
    return schemas[name](name=name, **values)


#: How a run's workers collect (``env.collector``; :mod:`dvs_rg.training.collectors`).
COLLECTORS = ("parallel", "processes", "ray")


#: The training rewards (computed in :mod:`dvs_rg.envs.rewards`): the paper's (Eq. 5-9,
#: computed by the session), TD3LVSL's hybrid one and the system's total time.
REWARDS = ("paper", "hybrid", "system")
#: The run loggers (:mod:`dvs_rg.training.logger`) and the package each needs.
BACKENDS = ("tensorboard", "wandb", "mlflow", "csv")
_PACKAGES = {"tensorboard": "tensorboard", "wandb": "wandb", "mlflow": "mlflow", "csv": None}


def check_backend(backend: str) -> None:
    """A known backend whose package is installed, else a :class:`ConfigError` saying which."""
    if backend not in BACKENDS:
        raise ConfigError(f"logger.backend={backend!r} is not allowed: one of {BACKENDS}")
    package = _PACKAGES[backend]
    if package is not None and importlib.util.find_spec(package) is None:
        raise ConfigError(
            f"logger.backend={backend!r} needs the {package} package, which is not installed: "
            f"pip install {package} (or choose one of {BACKENDS})"
        )


@dataclass
class FaultConfig:
    """A sensor-fault profile on the lane readings (``conf/faults/``); ``kind`` None: none."""

    #: "dropout" (reads 0), "freeze" (stuck at its value), "noise" (multiplicative), "nan".
    kind: str | None = None
    #: Per (lane, interval) probability; with "freeze", per lane and interval, for good.
    rate: float = 0.0
    noise_std: float = 0.2
    #: State-lane indices that may fail; None: every lane.
    lanes: list[int] | None = None
    seed: int = 0


@dataclass
class RewardConfig:
    """The training reward: "paper" (Eq. 5-9), "hybrid" (TD3LVSL: w_e·v̄_MA − w_r·risk) or
    "system" (−vehicles in the system per interval / ``system_ref``: it sums to −TTS_system)."""

    form: str = "paper"
    w_efficiency: float = 0.5
    w_risk: float = 0.5
    #: Vehicles that the "system" reward scores as −1 (about the lane drop's mean load).
    system_ref: float = 200.0

    def __post_init__(self) -> None:
        check(self.form in REWARDS, "env.reward.form", self.form, f"one of {REWARDS}")
        check(self.system_ref > 0, "env.reward.system_ref", self.system_ref, "a number of vehicles > 0")


@dataclass
class BaseConfig:
    """A controller that the learner's limits are a residual around (``env.base``; issue 35):
    the untrained policy posts exactly what it posts (:mod:`dvs_rg.envs.base_limits`)."""

    #: A controller of the registry (``dvs_rg/config/controllers.py``) that posts limits;
    #: None: no base (the learner posts its limits itself).
    controller: str | None = None
    #: Its settings: the fields of its settings class (a switch's on, off, min_hold, plan, ...).
    settings: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.controller is None:
            check(not self.settings, "env.base.settings", dict(self.settings), "empty without env.base.controller")
            return
        posting = [name for name, spec in CONTROLLER_SPECS.items() if spec.build is not None]
        check(self.controller in posting, "env.base.controller", self.controller, f"null or one of {posting}")
        self.config()

    def config(self) -> Any:
        """The controller's settings object (None: no base)."""
        if self.controller is None:
            return None
        cls = CONTROLLER_SPECS[self.controller].config_cls
        if cls is None:
            check(not self.settings, "env.base.settings", dict(self.settings), f"empty: {self.controller} has none")
            return None
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(self.settings) - set(allowed))
        check(not unknown, "env.base.settings", unknown, f"settings of {self.controller}: {allowed}")
        try:
            return cls(**dict(self.settings))
        except ConfigError as exc:
            raise ConfigError(f"env.base.settings.{exc}") from None


@dataclass
class EnvConfig:
    """The environment: simulation parameters, workers and demand seeds."""

    sim: SimConfig = field(default_factory=SimConfig)
    num_workers: int = 2
    #: Distinct training demands per worker (each warmed up once).
    demand_pool: int = DEMAND_POOL
    #: Held-out demand seeds for evaluation; training never draws small seeds like these.
    eval_demand_seeds: list[int] = field(default_factory=lambda: list(TRAIN_VALIDATION))
    #: Every worker of an iteration runs the same demand seed, so that the differences
    #: between their episodes are the policy's (common random numbers).
    paired_demand: bool = False
    #: One limit for all controlled lanes (VS-PPO) instead of one per lane.
    shared_limit: bool = False
    #: Post limits in steps of this size (m/s) from v_min; None: continuous. 2.2352 = 5 mph.
    action_step: float | None = None
    reward: RewardConfig = field(default_factory=RewardConfig)
    #: Sensor faults during training (evaluation takes its own profile).
    faults: FaultConfig = field(default_factory=FaultConfig)
    #: A controller the learner posts a residual around (none by default).
    base: BaseConfig = field(default_factory=BaseConfig)
    #: Seconds without an answer after which a worker counts as hung.
    pipe_timeout: float = 120.0
    #: Times a run restarts its SUMO workers after one crashes or hangs, before it stops.
    max_worker_restarts: int = 2
    #: "parallel": a ParallelEnv stepped from the parent; "processes": worker processes
    #: that each run a policy copy (torchrl's MultiSyncCollector); "ray": those workers
    #: as Ray actors (torchrl's RayCollector), whose runs also validate on Ray tasks.
    collector: str = "parallel"
    #: The Ray cluster of ``collector=ray``: "local" (start or join one here) or an address.
    ray_address: str = "local"

    def __post_init__(self) -> None:
        check(self.num_workers >= 1, "env.num_workers", self.num_workers, "a number >= 1")
        if self.collector != "ray":  # each worker is a SUMO process on this machine
            most = 4 * (os.cpu_count() or 1)
            check(self.num_workers <= most, "env.num_workers", self.num_workers,
                  f"at most {most} (4 SUMO processes per CPU here; env.collector=ray spreads more over a cluster)")  # fmt: skip
        check(self.demand_pool >= 1, "env.demand_pool", self.demand_pool, "a number >= 1")
        check(len(self.eval_demand_seeds) >= 1, "env.eval_demand_seeds", self.eval_demand_seeds,
              "at least one seed")  # fmt: skip
        check(self.pipe_timeout > 0, "env.pipe_timeout", self.pipe_timeout, "a number of seconds > 0")
        check(self.max_worker_restarts >= 0, "env.max_worker_restarts", self.max_worker_restarts, ">= 0")
        check(self.collector in COLLECTORS, "env.collector", self.collector, f"one of {COLLECTORS}")
        check(self.base.controller is None or not self.shared_limit, "env.base.controller", self.base.controller,
              "null with env.shared_limit=true (a base posts one limit per lane)")  # fmt: skip
        if self.action_step is not None:
            span = self.sim.v_max - self.sim.v_min
            check(0 < self.action_step <= span, "env.action_step", self.action_step,
                  f"null or a step in (0, v_max - v_min = {span:.2f}] m/s")  # fmt: skip


@dataclass
class ModelConfig:
    """Actor and critic networks."""

    #: "graph": the lane graph encoder on ``lane_nodes``; "flat": an MLP on ``observation``;
    #: "density": an MLP on the lane densities alone (TD3LVSL).
    state: str = "graph"
    #: Width D of the graph encoder's output per lane.
    embed_dim: int = 8
    hidden: list[int] = field(default_factory=lambda: [64, 64])
    #: The critic's hidden widths; None: ``hidden``.
    critic_hidden: list[int] | None = None
    #: Hidden activation: "tanh" or "relu".
    activation: str = "tanh"
    #: The actor's output onto [v_min, v_max]: "tanh" or "sigmoid" for TD3/DDPG; for PPO
    #: "tanh" (a TanhNormal, the paper's) or "clip" (a Gaussian in m/s clipped by the env,
    #: as Stable-Baselines3 does: no flat ends; dvs_rg/models/policy.py).
    squash: str = "tanh"
    #: Actor and critic read one graph encoder (else each has its own).
    share_encoder: bool = False
    self_loops: bool = True
    normalize_adjacency: bool = False
    #: The initial policy's mean limit (m/s) on every lane; None: the middle of [v_min, v_max].
    #: PPO's default (conf/model/graph.yaml): None, with a wide std, as a fixed 28 m/s
    #: everywhere is a poor plan (measured: AWT +41 % against no control on the validation
    #: seeds) that PPO started there hardly left in 100 episodes.
    init_limit: float | None = None
    #: PPO with squash "clip": the initial policy's mean limit per lane (m/s), e.g. the best
    #: constant plan of a study, so that training starts as that plan and learns a residual
    #: around it (the box's corners are allowed); overrides ``init_limit``. None: no plan.
    init_plan: list[float] | None = None
    #: The initial policy's standard deviation in the pre-tanh space (1.0 at the middle: ±1 std
    #: covers about 14-29 m/s); with squash "clip", in half ranges of the limits (1.0: 8.9 m/s).
    init_std: float = 1.0
    #: PPO: one learnt log-std per lane, independent of the state (starts at ``init_std``);
    #: else the actor's last layer outputs the scale beside the mean.
    state_independent_scale: bool = False
    #: PPO: the critic also reads the time of the episode (as a fraction of the window).
    critic_time: bool = False
    #: PPO around a base controller (``env.base``): the actor also reads the base's limits
    #: (in half ranges), so that its residual can depend on whether the base is on where
    #: the state alone cannot tell (the switch's hysteresis band). False: the state only.
    actor_base: bool = False

    def __post_init__(self) -> None:
        check(self.state in ("graph", "flat", "density"), "model.state", self.state,
              "one of ('graph', 'flat', 'density')")  # fmt: skip
        check(self.activation in ("tanh", "relu"), "model.activation", self.activation, "'tanh' or 'relu'")
        check(self.squash in ("tanh", "sigmoid", "clip"), "model.squash", self.squash,
              "'tanh' or 'sigmoid' (TD3/DDPG), 'tanh' or 'clip' (PPO)")  # fmt: skip
        check(self.embed_dim >= 1, "model.embed_dim", self.embed_dim, "a number >= 1")
        check(self.init_std > 0, "model.init_std", self.init_std, "a number > 0")
        check(self.init_plan is None or self.squash == "clip", "model.init_plan", self.init_plan,
              "null unless model.squash is 'clip' (a plan on the box's edge has no tanh preimage)")  # fmt: skip


@dataclass
class LoggerConfig:
    """TensorBoard logging, evaluation and checkpoint cadence."""

    eval_every: int = 10
    #: Processes for the validation episodes (the SUMO workers idle meanwhile).
    eval_jobs: int = 2
    checkpoint_every: int = 5
    progress: bool = True
    #: The main logger (torchrl's classes): "tensorboard", "wandb", "mlflow" or "csv".
    backend: str = "tensorboard"
    #: Also write every scalar to CSV (``RUN/csv/scalars/``).
    csv: bool = True
    #: The validation score that picks ``best.pt``: "return" (the paper's reward, higher
    #: is better) or "tts_system" (the system's total time, lower is better).
    select: str = "return"
    #: The initial policy is a candidate for ``best.pt``: validated before the first update.
    select_initial: bool = True
    #: A later policy replaces the best only if its paired gain on the validation seeds
    #: exceeds this many standard errors of the paired differences (0: any gain).
    select_margin: float = 0.0

    def __post_init__(self) -> None:
        check_backend(self.backend)
        check(self.eval_every >= 1, "logger.eval_every", self.eval_every, "a number >= 1")
        check(self.eval_jobs >= 1, "logger.eval_jobs", self.eval_jobs, "a number >= 1")
        check(self.checkpoint_every >= 1, "logger.checkpoint_every", self.checkpoint_every, "a number >= 1")
        check(self.select in SELECT, "logger.select", self.select, f"one of {tuple(SELECT)}")
        check(self.select_margin >= 0, "logger.select_margin", self.select_margin, "a number of standard errors >= 0")


@dataclass
class TrainConfig:
    """The whole run."""

    env: EnvConfig = field(default_factory=EnvConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    #: Typed by the base schema so that Hydra can merge any algorithm's schema into it; a
    #: base one built in Python becomes its algorithm's schema (:meth:`__post_init__`).
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    experiment: str = "rg"
    seed: int = 0
    #: Shrink every budget so that any experiment finishes in under a minute.
    smoke: bool = False
    #: A checkpoint to continue from (its folder or file); "auto": the run folder's own, if any.
    resume: str | None = None
    #: Resume even where this command's settings differ from the run's (the budget, the
    #: logging cadence and the fault handling may always change); never its experiment,
    #: seed or smoke.
    resume_with_changes: bool = False
    out_dir: str = MISSING

    def __post_init__(self) -> None:
        check(
            isinstance(self.seed, int) and not isinstance(self.seed, bool) and 0 <= self.seed < 2**31,
            "seed", self.seed, "a whole number in [0, 2**31)",
        )  # fmt: skip
        if type(self.algo) is AlgoConfig:  # the base schema (Python's default): its algorithm's own
            base = {f.name: getattr(self.algo, f.name) for f in fields(AlgoConfig)}
            self.algo = algo_config(**base)
        a, e = self.algo, self.env
        if a.name == "ppo" and (a.antithetic or a.advantage == "paired"):
            what = "algo.antithetic=true" if a.antithetic else "algo.advantage=paired"
            check(e.num_workers % 2 == 0, "env.num_workers", e.num_workers,
                  f"an even number with {what} (workers 2k and 2k+1 are partners)")  # fmt: skip
        if a.name == "ppo" and a.advantage == "paired":
            check(e.paired_demand, "env.paired_demand", e.paired_demand,
                  "true with algo.advantage=paired (partners must run the same demand)")  # fmt: skip
        if a.name == "ppo" and a.antithetic:
            check(a.exploration != "step" and e.collector == "parallel", "algo.antithetic", a.antithetic,
                  "false, unless algo.exploration is episode or ar1 and env.collector=parallel "
                  f"(here {a.exploration}, {e.collector}): the pairs are rows of one ParallelEnv batch")  # fmt: skip


def apply_smoke(cfg: TrainConfig) -> TrainConfig:
    """Shrink every budget: a 4-minute window (a peak starts within it), at most 2
    iterations, one evaluation seed, no validation of the initial policy."""
    window = 240
    onset = [min(v, window - 1) for v in cfg.env.sim.peak_onset]
    sim = replace(cfg.env.sim, window_end=cfg.env.sim.window_begin + window, peak_onset=onset)
    env = replace(cfg.env, sim=sim, eval_demand_seeds=cfg.env.eval_demand_seeds[:1], demand_pool=2)
    algo = replace(cfg.algo, iterations=min(cfg.algo.iterations, 2))
    if isinstance(algo, PPOConfig):
        algo = replace(algo, epochs=2, minibatch_size=8)
    if isinstance(algo, OffPolicyConfig):
        algo = replace(
            algo, learning_starts=min(algo.learning_starts, 8), batch_size=min(algo.batch_size, 16)
        )
    # the initial policy is not validated as a candidate: one validation fewer
    logger = replace(cfg.logger, eval_every=2, checkpoint_every=1, progress=False, select_initial=False)
    return replace(cfg, env=env, algo=algo, logger=logger)


def register_configs() -> None:
    """Store the schemas with Hydra (``conf/config.yaml`` names ``train_schema``)."""
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)
    for schema, key in schema_keys().items():
        cs.store(group="algo", name=key, node=schema)


def to_dataclass(cfg: DictConfig) -> TrainConfig:
    """The composed config as typed dataclasses (validated by SimConfig too); a bad
    simulation value is named by its key here (``env.sim.v_min=50.0 is not allowed: ...``)."""
    try:
        obj: Any = OmegaConf.to_object(cfg)
    except ConfigError as exc:
        text = str(exc)
        if text.split("=", 1)[0] in {f.name for f in fields(SimConfig)}:
            raise ConfigError(f"env.sim.{text}") from None
        raise
    return obj


class FolderCheck(Callback):
    """Hydra callback (``conf/config.yaml``): a run or sweep folder that cannot be made (a
    file in its way) is one ``error:`` line before Hydra makes any folder."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        _check_folder(config.hydra.run.dir, "hydra.run.dir")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        _check_folder(config.hydra.sweep.dir, "hydra.sweep.dir")


def _check_folder(path: str, key: str) -> None:
    try:
        check_out_dir(Path(path), key)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
