"""The ``algo`` group's schemas, one per algorithm (BenchMARL's way): what every method
has (:class:`AlgoConfig`), what the learners share (:class:`LearnerConfig`), and each
algorithm's own settings (a controller's sit in its own module: ``RuleSchema``,
``MtfcSchema``). ``conf/algo/NAME.yaml`` names its schema (``SCHEMA``) in its defaults list,
so a key that another algorithm owns fails at compose time; :func:`dvs_rg.config.schemas.algo_schemas`
maps every ``algo.name`` to its schema."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dvs_rg.core.errors import ConfigError, check

#: How PPO standardises advantages: over each minibatch, or per demand seed of the batch.
ADVANTAGE_NORMS = ("batch", "seed")
#: PPO's exploration noise in the pre-tanh space (dvs_rg.models.exploration).
EXPLORATIONS = ("step", "episode", "ar1")
#: PPO's advantage: GAE on the critic, or the return-to-go difference with the partner
#: worker on the same demand seed.
ADVANTAGES = ("gae", "paired")


@dataclass
class AlgoConfig:
    """What every learner and controller has (``algo``); each algorithm's own settings are
    in its schema (a subclass), which its ``conf/algo/*.yaml`` names, so a key that another
    algorithm owns (``algo.kl_target`` for TD3) fails at compose time."""

    #: The names a schema serves (None: any, the base that Python's defaults build) and its
    #: name in Hydra's ConfigStore (``conf/algo/*.yaml`` lists it in its defaults).
    NAMES: ClassVar[tuple[str, ...] | None] = None
    SCHEMA: ClassVar[str | None] = None

    #: "ppo", "td3", "ddpg", or a controller that does not learn: "no_vsl", "rule", "mtfc".
    name: str = "ppo"
    #: Training iterations; each collects ``episodes_per_iteration`` episodes per worker.
    iterations: int = 50
    episodes_per_iteration: int = 1

    def __post_init__(self) -> None:
        names = type(self).NAMES
        if names is not None:
            check(self.name in names, "algo.name", self.name,
                  f"one of {names} with this algo group (another algorithm: algo=<its name>, "
                  f"e.g. algo=td3, or +experiment=<experiment>)")  # fmt: skip
        for key in ("iterations", "episodes_per_iteration"):
            check(getattr(self, key) >= 1, f"algo.{key}", getattr(self, key), "a number >= 1")


@dataclass
class LearnerConfig(AlgoConfig):
    """What PPO, TD3 and DDPG share: the optimiser, the discount and the reward's scaling."""

    lr: float = 3e-4
    critic_lr: float = 1e-3
    #: Anneal both learning rates linearly to 0 over the run.
    anneal_lr: bool = True
    max_grad_norm: float = 0.5
    gamma: float = 0.99
    #: Advantages and value targets use (r - reward_loc) / reward_scale: centring the
    #: rewards (about 0.65 a step) keeps value targets near 0 (std ~3 with γ = 0.99), which
    #: the critic fits in a few epochs; a small scale inflates them and stalls it.
    reward_loc: float = 0.65
    reward_scale: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for key in ("lr", "critic_lr", "max_grad_norm", "reward_scale"):
            check(getattr(self, key) > 0, f"algo.{key}", getattr(self, key), "a number > 0")
        check(0 < self.gamma <= 1, "algo.gamma", self.gamma, "a number in (0, 1]")


@dataclass
class PPOConfig(LearnerConfig):
    """PPO with the clipped surrogate and the adaptive KL penalty (paper Algorithm 1)."""

    NAMES: ClassVar[tuple[str, ...]] = ("ppo",)
    SCHEMA: ClassVar[str] = "ppo_schema"
    name: str = "ppo"
    epochs: int = 30
    minibatch_size: int = 20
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
    #: "batch": standardise over each minibatch; "seed": over the episodes of each demand
    #: seed of the iteration (removes what the demand alone adds to an advantage).
    advantage_norm: str = "batch"
    #: Stop an iteration's epochs once a minibatch's KL(π_old‖π) exceeds kl_stop × kl_target
    #: (as Stable-Baselines3's target_kl); null: run every epoch.
    kl_stop: float | None = 1.5
    #: Pre-tanh exploration noise: "step" (fresh every decision, the paper's), "episode"
    #: (one draw per episode and worker) or "ar1" (correlated in time by exploration_rho).
    exploration: str = "step"
    #: AR(1) correlation of the noise from one decision to the next (exploration=ar1).
    exploration_rho: float = 0.9
    #: Worker 2k+1 explores with the negated noise of worker 2k (with env.paired_demand,
    #: the two run the same demand: their difference is the policy's response to ±noise).
    antithetic: bool = False
    #: "gae" (the critic's GAE, the paper's) or "paired": the discounted return-to-go
    #: difference with the partner worker of the same demand seed (workers 2k, 2k+1),
    #: divided by a running std of these differences (not by this batch's).
    advantage: str = "gae"
    #: [start, end]: the policy's std (model.init_std's units, one per lane, needs
    #: model.state_independent_scale) follows this line over the iterations instead of
    #: being learnt. Needed where σ's gradient is zero by construction (antithetic with
    #: advantage=paired and episode or ar1 noise: ±ε give the same (ε² - 1) and advantages ±D).
    sigma_schedule: list[float] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.sigma_schedule is None or (len(self.sigma_schedule) == 2 and min(self.sigma_schedule) > 0),
              "algo.sigma_schedule", self.sigma_schedule, "null or [start, end], two stds > 0")  # fmt: skip
        if sigma_blind(self) and self.sigma_schedule is None:
            raise ConfigError(
                f"algo.sigma_schedule=null is not allowed with antithetic=true, advantage=paired and "
                f"exploration={self.exploration}: the pair's gradient of the policy's std is zero by "
                "construction, so it never learns; set algo.sigma_schedule=[start, end] (e.g. [1.0, 0.2]) "
                "or algo.antithetic=false"
            )
        for key in ("epochs", "minibatch_size"):
            check(getattr(self, key) >= 1, f"algo.{key}", getattr(self, key), "a number >= 1")
        check(0 < self.gae_lambda <= 1, "algo.gae_lambda", self.gae_lambda, "a number in (0, 1]")
        check(self.clip_epsilon is None or self.clip_epsilon > 0, "algo.clip_epsilon", self.clip_epsilon,
              "null (no clipping) or a number > 0")  # fmt: skip
        check(self.advantage_norm in ADVANTAGE_NORMS, "algo.advantage_norm", self.advantage_norm,
              f"one of {ADVANTAGE_NORMS}")  # fmt: skip
        check(self.exploration in EXPLORATIONS, "algo.exploration", self.exploration, f"one of {EXPLORATIONS}")
        check(0 <= self.exploration_rho < 1, "algo.exploration_rho", self.exploration_rho, "a correlation in [0, 1)")
        check(self.advantage in ADVANTAGES, "algo.advantage", self.advantage, f"one of {ADVANTAGES}")
        check(self.kl_stop is None or self.kl_stop > 0, "algo.kl_stop", self.kl_stop,
              "null (no early stop) or a multiple of kl_target > 0")  # fmt: skip


def advantage_scaling(config: PPOConfig) -> str:
    """How PPO scales its advantages, decided here once: ``"paired"`` (by the running std of
    the paired differences), ``"seed"`` (standardised per demand seed of the batch),
    ``"minibatch"`` (standardised over each minibatch, in the loss) or ``"none"``."""
    if config.advantage == "paired":
        return "paired"
    if config.advantage_norm == "seed":
        return "seed"
    return "minibatch" if config.normalize_advantage else "none"


def sigma_blind(config: PPOConfig) -> bool:
    """Whether ``config``'s batches carry no gradient for the policy's std: mirrored noise
    held over steps (``episode``, ``ar1``) with the paired advantage."""
    return config.antithetic and config.advantage == "paired" and config.exploration != "step"


@dataclass
class OffPolicyConfig(LearnerConfig):
    """TD3 or DDPG: torchrl's losses with target networks and a replay buffer."""

    NAMES: ClassVar[tuple[str, ...]] = ("td3", "ddpg")
    SCHEMA: ClassVar[str] = "offpolicy_schema"
    name: str = "td3"
    buffer_size: int = 100_000
    batch_size: int = 128
    #: Gradient steps per collected transition.
    updates_per_step: float = 1.0
    #: Transitions collected before the first gradient step.
    learning_starts: int = 160
    #: Soft target update: θ' ← τ θ + (1 - τ) θ'.
    tau: float = 0.005
    #: TD3: the actor and the targets move every ``policy_delay`` critic steps.
    policy_delay: int = 2
    #: TD3 target smoothing noise and its clip, as fractions of the action range.
    policy_noise: float = 0.1
    noise_clip: float = 0.25
    #: Gaussian exploration noise (fraction of the action range), annealed over the run.
    exploration_sigma: float = 0.2
    exploration_sigma_end: float = 0.02
    #: Collected frames over which the noise anneals (8000: the 100 episodes of 80 steps).
    #: A count of its own, not the run's length, so a stopped-and-resumed run and an
    #: uninterrupted one explore alike.
    exploration_anneal_frames: int = 8000

    def __post_init__(self) -> None:
        super().__post_init__()
        for key in ("batch_size", "buffer_size", "policy_delay", "exploration_anneal_frames"):
            check(getattr(self, key) >= 1, f"algo.{key}", getattr(self, key), "a number >= 1")
        check(self.updates_per_step > 0, "algo.updates_per_step", self.updates_per_step, "a number > 0")
        check(0 < self.tau <= 1, "algo.tau", self.tau, "a number in (0, 1]")


@dataclass
class ControllerConfig(AlgoConfig):
    """A controller that does not learn: one iteration through the same collector, then the
    validation episodes. No-VSL has no settings; a controller with settings has a schema of
    its own, in its module, that adds them (``RuleSchema``, ``MtfcSchema``)."""

    NAMES: ClassVar[tuple[str, ...]] = ("no_vsl",)
    SCHEMA: ClassVar[str] = "controller_schema"
    name: str = "no_vsl"
    iterations: int = 1
