"""Controllers that do not learn: no control (every controlled lane at v_max), fixed limits,
and piecewise-constant plans."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from dvs_rg.core.errors import check


class ConstantLimits:
    """A policy that posts ``action`` (m/s, one per controlled lane) at every step;
    picklable, so that worker processes and Ray actors can run it."""

    def __init__(self, action: torch.Tensor) -> None:
        self.action = action

    def __call__(self, td: TensorDictBase) -> TensorDictBase:  # torchrl matches the name "td"
        td["action"] = self.action.expand(*td.batch_size, *self.action.shape).clone()
        return td


def no_control_policy(env: EnvBase) -> ConstantLimits:
    """No-VSL: every controlled lane at the top of the action range (v_max)."""
    return ConstantLimits(env.full_action_spec_unbatched["action"].space.high)


class fixed_limits_policy:  # noqa: N801 (used like the function it replaced)
    """A fixed plan: ``limits`` (m/s, one per controlled lane) posted all episode long.
    Called with the env, it returns the policy (picklable, for parallel evaluation)."""

    def __init__(self, limits: list[float]) -> None:
        self.limits = [float(v) for v in limits]

    def __call__(self, env: EnvBase):
        limits = self.limits
        spec = env.full_action_spec_unbatched["action"]
        check(len(limits) == spec.shape[-1], "fixed limits", limits, f"{spec.shape[-1]} values, one per lane")
        low, high = spec.space.low.min(), spec.space.high.max()
        action = torch.tensor(limits, dtype=spec.dtype)  # compared as posted: 12.88 is at the bound
        check(bool(((action >= low) & (action <= high)).all()), "fixed limits", limits,
              f"speeds in [{float(low):g}, {float(high):g}] m/s")  # fmt: skip

        return ConstantLimits(action)


@dataclass(frozen=True)
class PiecewisePlan:
    """Limits ``[segment][lane]`` (m/s), each segment an equal share of the window.
    Called with the environment, returns its policy (which reads the observation's time)."""

    limits: tuple[tuple[float, ...], ...]
    begin: int
    end: int

    def segment(self, t: int) -> int:
        s = len(self.limits)
        return min(s - 1, max(0, (t - self.begin) * s // (self.end - self.begin)))

    def __call__(self, env):
        spec = env.full_action_spec_unbatched["action"]
        check(all(len(seg) == spec.shape[-1] for seg in self.limits), "plan", self.limits,
              f"{spec.shape[-1]} limits per segment, one per controlled lane")  # fmt: skip
        table = torch.tensor(self.limits, dtype=spec.dtype)

        def policy(td: TensorDictBase) -> TensorDictBase:
            t = int(td["time"].reshape(-1)[0])
            td["action"] = table[self.segment(t)].expand(*td.batch_size, table.shape[-1]).clone()
            return td

        return policy


@dataclass(frozen=True)
class ClockPlan:
    """A time-of-day plan: ``limits`` (m/s, one per controlled lane) over ``[on, off)`` s of
    simulation time, v_max on every lane before and after. It knows the clock, not the
    traffic. Called with the environment, returns its policy (which reads ``time``)."""

    limits: tuple[float, ...]
    on: int
    off: int

    def window(self, seed: int) -> tuple[int, int]:
        """The times the plan is on over, on demand seed ``seed`` (the same on every seed)."""
        return self.on, self.off

    def __call__(self, env):
        spec = env.full_action_spec_unbatched["action"]
        check(len(self.limits) == spec.shape[-1], "plan", self.limits,
              f"{spec.shape[-1]} limits, one per controlled lane")  # fmt: skip
        on = torch.tensor(self.limits, dtype=spec.dtype)
        off = spec.space.high.to(spec.dtype).expand(on.shape)
        window = self.window

        def policy(td: TensorDictBase) -> TensorDictBase:
            t = int(td["time"].reshape(-1)[0])
            begin, end = window(int(td["demand_seed"].reshape(-1)[0]))
            table = on if begin <= t < end else off
            td["action"] = table.expand(*td.batch_size, table.shape[-1]).clone()
            return td

        return policy


@dataclass(frozen=True)
class OnsetPlan(ClockPlan):
    """An oracle: the clock plan ``limits`` over each demand seed's own peak, known in advance
    (``sim.peak(seed)``): on from ``on`` s after the seed's ramp up begins to ``off`` s after
    its ramp down ends (either may be negative). An upper bound no controller can reach."""

    sim: object = None

    def window(self, seed: int) -> tuple[int, int]:
        peak = self.sim.peak(seed)
        return peak.onset - peak.ramp + self.on, peak.end + peak.ramp + self.off
