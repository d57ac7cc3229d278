"""An environment configured like a run: faults, a base controller, shared limit, limit
steps, training reward.

Training and evaluation build their environments with :func:`configure`, so a method is
evaluated through exactly the action path (shared limit, 5-mph steps) it was trained on.
"""

from __future__ import annotations

from collections.abc import Callable

from torchrl.envs import TransformedEnv

from dvs_rg.config.schemas import EnvConfig, FaultConfig
from dvs_rg.core.errors import check
from dvs_rg.envs.base_limits import BaseLimits
from dvs_rg.envs.faults import LaneSensorFaults
from dvs_rg.envs.merge_env import with_faults, with_shared_limit
from dvs_rg.envs.transforms import HybridReward, QuantizeLimits, SystemTimeReward


def fault_transform(faults: FaultConfig) -> LaneSensorFaults | None:
    """The sensor-fault transform of a profile, or None for a profile without faults."""
    if faults.kind is None or faults.kind == "none":
        return None
    return LaneSensorFaults(faults.kind, faults.rate, faults.lanes, faults.noise_std, faults.seed)


def configure(
    env: TransformedEnv, cfg: EnvConfig, *, training: bool, faults: FaultConfig | None = None,
    base: Callable | None = None,
) -> TransformedEnv:
    """``env`` with the run's transforms. ``faults`` overrides ``cfg.faults``; the hybrid
    and system rewards apply in training only (evaluation scores every method by the paper's
    reward). ``base``: the controller of ``cfg.base``, built above this layer
    (:func:`dvs_rg.algorithms.base_controller.configure` builds it and calls this)."""
    check((base is None) == (cfg.base.controller is None), "env.base.controller", cfg.base.controller,
          "built and passed as configure(base=...) (dvs_rg.algorithms.base_controller.configure)")  # fmt: skip
    corrupt = fault_transform(faults if faults is not None else cfg.faults)
    if corrupt is not None:
        with_faults(env, corrupt)
    if base is not None:  # it reads the readings as the policy does: after the faults
        space = env.full_action_spec_unbatched["action"].space
        env.append_transform(BaseLimits(base, space.low, space.high))
    if cfg.shared_limit:
        with_shared_limit(env)
    if cfg.action_step is not None:
        env.append_transform(QuantizeLimits(cfg.sim.v_min, cfg.sim.v_max, cfg.action_step))
    if training and cfg.reward.form == "hybrid":
        env.append_transform(HybridReward(cfg.reward.w_efficiency, cfg.reward.w_risk))
    if training and cfg.reward.form == "system":
        env.append_transform(SystemTimeReward(cfg.sim.control_interval, cfg.reward.system_ref))
    return env
