"""The base controller of a learner that posts a residual around it (``env.base``, issue 35).

The environment layer holds the transform (:class:`~dvs_rg.envs.base_limits.BaseLimits`);
the controller is built here, from the registry, where controllers live, and handed to
:func:`dvs_rg.envs.setup.configure`. Every run, evaluation and replay builds its
environment through :func:`configure`.
"""

from __future__ import annotations

from collections.abc import Callable

from torchrl.envs import TransformedEnv

from dvs_rg.algorithms.registry import make_controller
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.envs import setup
from dvs_rg.sim.layouts import scenario_layout


def base_controller(env: TransformedEnv, cfg: EnvConfig) -> Callable | None:
    """The controller of ``cfg.base`` on ``env``'s action range, or None without one."""
    if cfg.base.controller is None:
        return None
    return make_controller(cfg.base.controller, env, scenario_layout(cfg.sim), cfg.base.config())


def configure(env: TransformedEnv, cfg: EnvConfig, **kwargs) -> TransformedEnv:
    """:func:`dvs_rg.envs.setup.configure` with ``cfg``'s base controller built."""
    return setup.configure(env, cfg, base=base_controller(env, cfg), **kwargs)
