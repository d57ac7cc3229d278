"""Hydra schemas: every config group is a dataclass, so a typo or a wrong type fails at
compose time with the key's name. ``conf/`` holds the YAML that fills them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from dvs_rg.sim.config import SimConfig


@dataclass
class EnvConfig:
    """The environment: simulation parameters, workers and demand seeds."""

    sim: SimConfig = field(default_factory=SimConfig)
    num_workers: int = 2
    #: Distinct training demands per worker (each warmed up once).
    demand_pool: int = 16
    #: Held-out demand seeds for evaluation; training never draws small seeds like these.
    eval_demand_seeds: list[int] = field(default_factory=lambda: [10001, 10002, 10003, 10004])
    #: One limit for all controlled lanes (VS-PPO) instead of one per lane.
    shared_limit: bool = False


@dataclass
class ModelConfig:
    """Actor and critic networks."""

    #: "graph": the lane graph encoder on ``lane_nodes``; "flat": an MLP on ``observation``.
    state: str = "graph"
    #: Width D of the graph encoder's output per lane.
    embed_dim: int = 8
    hidden: list[int] = field(default_factory=lambda: [64, 64])
    #: Actor and critic read one graph encoder (else each has its own).
    share_encoder: bool = False
    self_loops: bool = True
    normalize_adjacency: bool = False
    #: The initial policy's mean limit (m/s) on every lane; None: the middle of [v_min, v_max].
    #: 28 m/s starts close to no control (30.76): PPO then searches for limits that improve
    #: on it instead of first climbing out of random 12-31 m/s limits (measured: 100 episodes
    #: from the middle of the range barely reach no control's return).
    init_limit: float | None = 28.0
    #: The initial policy's standard deviation in the pre-tanh space (0.5: about 25-30 m/s).
    init_std: float = 0.5


@dataclass
class AlgoConfig:
    """PPO with the clipped surrogate and the adaptive KL penalty (paper Algorithm 1)."""

    name: str = "ppo"
    #: Training iterations; each collects ``episodes_per_iteration`` episodes per worker.
    iterations: int = 50
    episodes_per_iteration: int = 1
    epochs: int = 10
    minibatch_size: int = 40
    lr: float = 3e-4
    critic_lr: float = 1e-3
    #: Anneal both learning rates linearly to 0 over the iterations (as CleanRL does).
    anneal_lr: bool = True
    max_grad_norm: float = 0.5
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_epsilon: float | None = 0.2
    use_kl: bool = True
    kl_coef: float = 0.2
    kl_target: float = 0.01
    beta_low: float = 0.5
    beta_high: float = 2.0
    alpha: float = 1.5
    entropy_coeff: float = 0.0
    critic_coeff: float = 0.5
    normalize_advantage: bool = True
    #: Advantages and value targets use (r - reward_loc) / reward_scale: centring the
    #: rewards (about 0.65 a step) keeps value targets near 0 (std ~3 with γ = 0.99), which
    #: the critic fits in a few epochs; a small scale inflates them and stalls it.
    reward_loc: float = 0.65
    reward_scale: float = 1.0


@dataclass
class LoggerConfig:
    """TensorBoard logging, evaluation and checkpoint cadence."""

    eval_every: int = 10
    checkpoint_every: int = 5
    progress: bool = True


@dataclass
class TrainConfig:
    """The whole run."""

    env: EnvConfig = field(default_factory=EnvConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    experiment: str = "rg"
    seed: int = 0
    #: Shrink every budget so that any experiment finishes in under a minute.
    smoke: bool = False
    #: A checkpoint to continue from (its folder or file).
    resume: str | None = None
    out_dir: str = MISSING


def register_configs() -> None:
    """Store the schemas with Hydra (``conf/config.yaml`` names ``train_schema``)."""
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)


def to_dataclass(cfg: DictConfig) -> TrainConfig:
    """The composed config as typed dataclasses (validated by SimConfig too)."""
    obj: Any = OmegaConf.to_object(cfg)
    return obj
