"""An environment configured like a run: faults, a base controller, shared limit, limit
steps, training reward.

Training and evaluation build their environments with :func:`configure`, so a method is
evaluated through exactly the action path (shared limit, 5-mph steps) it was trained on.
"""

from __future__ import annotations

from torchrl.envs import TransformedEnv

from dvs_rg.config.controllers import CONTROLLERS
from dvs_rg.config.schemas import BaseConfig, EnvConfig, FaultConfig
from dvs_rg.envs.base_limits import BaseLimits
from dvs_rg.envs.faults import LaneSensorFaults
from dvs_rg.envs.merge_env import with_faults, with_shared_limit
from dvs_rg.envs.transforms import HybridReward, QuantizeLimits, SystemTimeReward
from dvs_rg.sim.layouts import scenario_layout


def fault_transform(faults: FaultConfig) -> LaneSensorFaults | None:
    """The sensor-fault transform of a profile, or None for a profile without faults."""
    if faults.kind is None or faults.kind == "none":
        return None
    return LaneSensorFaults(faults.kind, faults.rate, faults.lanes, faults.noise_std, faults.seed)


def base_transform(env: TransformedEnv, base: BaseConfig, sim) -> BaseLimits | None:
    """The transform that writes ``base``'s limits into the observation, or None without one."""
    if base.controller is None:
        return None
    space = env.full_action_spec_unbatched["action"].space
    low, high = float(space.low.min()), float(space.high.max())
    controller = CONTROLLERS[base.controller].builder()(scenario_layout(sim), low, high, base.config())
    return BaseLimits(controller, space.low, space.high)


def configure(
    env: TransformedEnv, cfg: EnvConfig, *, training: bool, faults: FaultConfig | None = None
) -> TransformedEnv:
    """``env`` with the run's transforms. ``faults`` overrides ``cfg.faults``; the hybrid
    and system rewards apply in training only (evaluation scores every method by the paper's reward)."""
    corrupt = fault_transform(faults if faults is not None else cfg.faults)
    if corrupt is not None:
        with_faults(env, corrupt)
    base = base_transform(env, cfg.base, cfg.sim)
    if base is not None:  # it reads the readings as the policy does: after the faults
        env.append_transform(base)
    if cfg.shared_limit:
        with_shared_limit(env)
    if cfg.action_step is not None:
        env.append_transform(QuantizeLimits(cfg.sim.v_min, cfg.sim.v_max, cfg.action_step))
    if training and cfg.reward.form == "hybrid":
        env.append_transform(HybridReward(cfg.reward.w_efficiency, cfg.reward.w_risk))
    if training and cfg.reward.form == "system":
        env.append_transform(SystemTimeReward(cfg.sim.control_interval, cfg.reward.system_ref))
    return env
