"""The learners behind one small surface: build one from the config, or its evaluation actor.

Each learner has ``policy`` (the collecting policy), ``set_progress(iteration)``,
``update(batch, generator) -> stats``, ``state_dict()`` and ``load_state_dict()``; the
actor returned beside it is the deterministic policy that evaluation and checkpoints use.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import torch
from torch import nn
from torchrl.envs import EnvBase

from dvs_rg.algorithms.baselines import no_control_policy
from dvs_rg.algorithms.offpolicy import OffPolicy, build_actor_qvalue
from dvs_rg.algorithms.ppo import PPO, build_actor_critic
from dvs_rg.config import controllers
from dvs_rg.config.schemas import AlgoConfig, LearnerConfig, ModelConfig, OffPolicyConfig, PPOConfig
from dvs_rg.core.errors import check
from dvs_rg.scenario.layout import Layout


@dataclasses.dataclass(frozen=True)
class LearnerSpec:
    """A learner: its schema (``algo``) and its builders."""

    schema: type[LearnerConfig]
    #: ``(model, algo, env, adjacency, window) -> (actor, learner)``.
    build: Callable
    #: ``(model, env, adjacency) -> actor``: an untrained actor of a checkpoint's shape.
    eval_actor: Callable


def _build_ppo(model, algo, env, adjacency, window):
    actor, critic = build_actor_critic(model, env, adjacency, window)
    return actor, PPO.build(actor, critic, algo)


def _ppo_actor(model, env, adjacency):
    # the actor alone: a critic that reads the episode's time is not built
    return build_actor_critic(dataclasses.replace(model, critic_time=False), env, adjacency)[0]


def _build_offpolicy(model, algo, env, adjacency, window):
    actor, qvalue = build_actor_qvalue(model, env, adjacency)
    spec = env.full_action_spec_unbatched["action"]
    return actor, OffPolicy.build(actor, qvalue, spec, actor.in_keys[0], algo)


def _offpolicy_actor(model, env, adjacency):
    return build_actor_qvalue(model, env, adjacency)[0]


#: Every learner by ``algo.name``; a new one is a module in ``algorithms/``, its schema
#: (``NAMES`` lists it; :func:`dvs_rg.config.schemas.algo_schemas` names its class) and its entry here.
LEARNERS: dict[str, LearnerSpec] = {
    "ppo": LearnerSpec(PPOConfig, _build_ppo, _ppo_actor),
    "td3": LearnerSpec(OffPolicyConfig, _build_offpolicy, _offpolicy_actor),
    "ddpg": LearnerSpec(OffPolicyConfig, _build_offpolicy, _offpolicy_actor),
}


class Controller(nn.Module):
    """A controller that does not learn, behind the learner's surface (no gradient steps)."""

    def __init__(self, policy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, td):
        return self.policy(td)

    def set_progress(self, iteration: int) -> None:
        pass

    def update(self, batch, generator=None) -> dict[str, float]:
        return {}

    def load_state_dict(self, state, strict: bool = True, assign: bool = False):
        return None

    def state_dict(self, *args, **kwargs) -> dict:
        return {}


def make_controller(name: str, env: EnvBase, layout: Layout, config=None):
    """A controller of :data:`controllers.CONTROLLERS` on ``env``'s action range (``layout``:
    the scenario's lanes), with its settings (``config``; None: its defaults)."""
    check(name in controllers.CONTROLLERS, "algo.name", name, f"one of {tuple(controllers.CONTROLLERS)}")
    controller = controllers.CONTROLLERS[name]
    if controller.build is None:
        return no_control_policy(env)
    spec = env.full_action_spec_unbatched["action"]
    check(spec.shape[-1] == len(layout.controlled_lanes), "env.sim.controlled_areas", spec.shape[-1],
          f"{controller.label} sets the {len(layout.controlled_lanes)} lanes of {layout.controlled_area}")  # fmt: skip
    low, high = float(spec.space.low.min()), float(spec.space.high.max())
    if config is None and controller.config_cls is not None:
        config = controller.config_cls()
    return controller.builder()(layout, low, high, config)


def build_learner(
    model: ModelConfig,
    algo: AlgoConfig,
    env: EnvBase,
    adjacency: torch.Tensor,
    layout: Layout | None = None,
    window: tuple[float, float] | None = None,
):
    """``(actor, learner)`` for ``algo.name`` (``layout``: the lanes, for a controller that
    does not learn, whose settings are in ``algo``; ``window``: the episode's begin and end,
    for a critic that reads the time)."""
    if algo.name in controllers.CONTROLLERS:  # read live: a registered controller too
        config = controllers.settings(algo.name, algo)
        controller = Controller(make_controller(algo.name, env, layout, config))
        return controller, controller
    check(algo.name in LEARNERS, "algo.name", algo.name, f"one of {(*LEARNERS, *controllers.CONTROLLERS)}")
    return LEARNERS[algo.name].build(model, algo, env, adjacency, window)


def build_eval_actor(model: ModelConfig, algo_name: str, env: EnvBase, adjacency: torch.Tensor) -> nn.Module:
    """An untrained actor of the shape a checkpoint's ``actor`` holds."""
    check(algo_name in LEARNERS, "algo.name", algo_name, f"one of {tuple(LEARNERS)}")
    return LEARNERS[algo_name].eval_actor(model, env, adjacency)
