"""Sensor faults on the raw lane readings, and the sanitiser that keeps controllers sane.

Both are TensorDict transforms on ``lane_occupancy`` and ``lane_speed``, placed before
:class:`~dvs_rg.envs.transforms.LaneNodeFeatures`:

- :class:`LaneSensorFaults` corrupts readings, lane by lane with a rate: ``dropout`` (the
  detector reports nothing: 0), ``freeze`` (a lane's readings stay at their value when it
  froze, for the rest of the episode), ``noise`` (multiplicative Gaussian noise), ``nan``.
- :class:`SanitizeReadings` replaces every non-finite reading by the lane's last valid one
  (free flow before any), and clips occupancy to [0, 1] and speed to [0, speed_cap].
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from dvs_rg.core.errors import check

FAULT_KINDS = ("dropout", "freeze", "noise", "nan")
READINGS = ("lane_occupancy", "lane_speed")


class LaneSensorFaults(Transform):
    """Faulty lane detectors: each (lane, step) fails with probability ``rate``; with
    ``freeze``, each lane freezes with that probability per step and stays frozen.

    ``lanes`` restricts the faults to some state-lane indices; ``seed`` makes them
    reproducible (the generator restarts at every reset only if ``reseed_on_reset``).
    """

    def __init__(
        self,
        kind: str,
        rate: float,
        lanes: list[int] | None = None,
        noise_std: float = 0.2,
        seed: int = 0,
        in_keys=READINGS,
    ) -> None:
        check(kind in FAULT_KINDS, "faults.kind", kind, f"one of {FAULT_KINDS}")
        check(0.0 <= rate <= 1.0, "faults.rate", rate, "a probability in [0, 1]")
        check(noise_std >= 0.0, "faults.noise_std", noise_std, ">= 0")
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.kind, self.rate, self.noise_std = kind, float(rate), float(noise_std)
        self.lanes = None if lanes is None else list(lanes)
        self.generator = torch.Generator().manual_seed(seed)
        self._frozen: torch.Tensor | None = None  # lanes frozen so far
        self._held: dict[str, torch.Tensor] = {}

    def _mask(self, like: torch.Tensor) -> torch.Tensor:
        mask = torch.rand(like.shape, generator=self.generator) < self.rate
        if self.lanes is not None:
            allowed = torch.zeros(like.shape[-1], dtype=torch.bool)
            allowed[self.lanes] = True
            mask &= allowed
        return mask.to(like.device)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        first = next_tensordict.get(self.in_keys[0])
        mask = self._mask(first)
        if self.kind == "freeze":
            self._frozen = mask if self._frozen is None else (self._frozen | mask)
            mask = self._frozen
        for key in self.in_keys:
            value = next_tensordict.get(key)
            if self.kind == "dropout":
                value = torch.where(mask, torch.zeros_like(value), value)
            elif self.kind == "nan":
                value = torch.where(mask, torch.full_like(value, float("nan")), value)
            elif self.kind == "noise":
                noise = torch.randn(value.shape, generator=self.generator).to(value) * self.noise_std
                value = torch.where(mask, (value * (1 + noise)).clamp_min(0.0), value)
            else:  # freeze: hold the value each lane had when it froze
                held = self._held.get(key)
                if held is None:
                    held = value.clone()
                held = torch.where(mask, held, value)
                self._held[key] = held
                value = held
            next_tensordict.set(key, value)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        self._frozen = None
        self._held = {}
        return self._call(tensordict_reset)


class SanitizeReadings(Transform):
    """Non-finite readings → the lane's last valid reading; values clipped to their range.

    Before any valid reading of a lane, free flow stands in (occupancy 0, speed ``free_speed``).
    Controllers downstream therefore never see NaN or out-of-range inputs.
    """

    def __init__(self, free_speed: float, speed_cap: float, in_keys=READINGS) -> None:
        check(0 < free_speed <= speed_cap, "free_speed", free_speed, f"in (0, speed_cap={speed_cap}]")
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.bounds = {in_keys[0]: (0.0, 1.0, 0.0), in_keys[1]: (0.0, float(speed_cap), float(free_speed))}
        self._last: dict[str, torch.Tensor] = {}

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for key in self.in_keys:
            value = next_tensordict.get(key)
            low, high, fallback = self.bounds[key]
            last = self._last.get(key)
            if last is None or last.shape != value.shape:
                last = torch.full_like(value, fallback)
            clean = torch.where(torch.isfinite(value), value, last).clamp(low, high)
            self._last[key] = clean.detach().clone()
            next_tensordict.set(key, clean)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        self._last = {}
        return self._call(tensordict_reset)
