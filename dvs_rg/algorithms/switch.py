"""A switching feedback reference: a fitted plan while the bottleneck is loaded, v_max otherwise.

Each control interval the controller reads the mean occupancy (or speed) of the watched
lanes over the last interval. Off, it switches on when the reading crosses ``on``; on, it
switches off when the reading crosses back past ``off``, the hysteresis between them keeping
it from chattering. After a switch it holds for at least ``min_hold`` intervals. On, it posts
``plan``; off, v_max on every controlled lane. It starts off at each episode (an
observation's ``time`` not after the last one seen, or a new batch shape). A missing (NaN)
reading keeps the state. Settings: :class:`~dvs_rg.config.controller_settings.SwitchConfig`.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from dvs_rg.config.controller_settings import SwitchConfig, SwitchSchema  # noqa: F401 (its settings' home)
from dvs_rg.core.errors import check
from dvs_rg.scenario.layout import Layout


class SwitchController:
    """A stateful policy over raw lane readings: writes ``action``. Picklable."""

    def __init__(
        self, layout: Layout, v_min: float, v_max: float, config: SwitchConfig | None = None
    ) -> None:
        self.config = c = config or SwitchConfig()
        check(v_min < v_max, "v_min", v_min, f"a speed below v_max={v_max}")
        controlled = len(layout.controlled_lanes)
        plan = c.plan if c.plan is not None else [v_min] * controlled
        check(
            len(plan) == controlled,
            "plan",
            c.plan,
            f"{controlled} limits, one per lane of {layout.controlled_area}",
        )
        # the bounds come as the action spec's float32: a plan at 12.88 is at v_min
        check(all(v_min - 1e-4 <= v <= v_max + 1e-4 for v in plan), "plan", c.plan,
              f"limits in [{v_min:g}, {v_max:g}] m/s")  # fmt: skip
        plan = [min(max(v, v_min), v_max) for v in plan]
        known = list(layout.areas)
        areas = c.areas or known
        check(all(a in known for a in areas), "areas", c.areas, f"areas of the layout: {known}")
        self.watched = [i for a in areas for i in layout.area_indices(a)]
        self.on_limits = torch.tensor(plan, dtype=torch.float32)
        # the thresholds as the readings are compared: float32, like the readings themselves
        self.thresholds = torch.tensor([c.on, c.off], dtype=torch.float32)
        self.off_limits = torch.full((controlled,), float(v_max), dtype=torch.float32)
        self.reset()

    def reset(self) -> None:
        """Start the next call's episode off."""
        self.on: torch.Tensor | None = None
        self.held: torch.Tensor | None = None
        self.last_time: torch.Tensor | None = None

    def reading(self, occupancy: torch.Tensor, speed: torch.Tensor) -> torch.Tensor:
        """The watched reading ``[..., 1]`` from lane readings ``[..., lanes]``."""
        values = occupancy if self.config.reading == "occupancy" else speed
        return torch.nanmean(values[..., self.watched].to(torch.float32), -1, keepdim=True)

    def step(self, reading: torch.Tensor, time: torch.Tensor | None = None) -> torch.Tensor:
        """One interval: the new on/off state ``[..., 1]`` (bool) from ``reading``."""
        c = self.config
        if self.on is None or self.on.shape != reading.shape:
            self.on = torch.zeros_like(reading, dtype=torch.bool)
            self.held = torch.full_like(reading, c.min_hold, dtype=torch.int64)
        elif time is not None and self.last_time is not None and self.last_time.shape == time.shape:
            new = time <= self.last_time
            self.on = torch.where(new, False, self.on)
            self.held = torch.where(new, c.min_hold, self.held)
        on, off = self.thresholds
        if c.reading == "occupancy":
            turn_on, turn_off = reading >= on, reading <= off
        else:
            turn_on, turn_off = reading <= on, reading >= off
        free = (self.held >= c.min_hold) & ~reading.isnan()
        switch = free & torch.where(self.on, turn_off, turn_on)
        self.on = self.on ^ switch
        self.held = torch.where(switch, 1, self.held + 1)
        if time is not None:
            self.last_time = time.clone()
        return self.on

    def limits(
        self, occupancy: torch.Tensor, speed: torch.Tensor, time: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Limits ``[..., controlled]`` from readings ``[..., lanes]``."""
        on = self.step(self.reading(occupancy, speed), time)
        return torch.where(on, self.on_limits, self.off_limits)

    def __call__(self, td: TensorDictBase) -> TensorDictBase:  # torchrl matches the name "td"
        td["action"] = self.limits(td["lane_occupancy"], td["lane_speed"], td.get("time", None)).contiguous()
        return td
