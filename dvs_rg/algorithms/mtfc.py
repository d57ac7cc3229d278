"""MTFC: mainstream traffic flow control with VSL, a PI feedback on the bottleneck occupancy
(after Carlson, Papageorgiou, Messmer et al., IEEE T-ITS 2011).

Each control interval k the normalised control signal ``b`` follows the velocity-form PI law

    b(k) = clip(b(k-1) + k_p · (o(k-1) - o(k)) + k_i · (o_target - o(k)), b_min, 1)

with ``o(k)`` the bottleneck occupancy (fraction) of the last interval, and the posted limit
is ``v_min + b(k) · (v_max - v_min)``: b = 1 is no restriction (v_max), b = 0 is v_min.
``b`` starts at 1, and at an episode's first interval o(k-1) = o(k) (no proportional kick).

- ``variant="uniform"``: one loop on the mean occupancy of the bottleneck ``areas`` (default
  the merge area) sets one limit on every controlled lane.
- ``variant="lanes"``: one loop per controlled lane on the highest occupancy of the state
  lanes it feeds within ``depth`` hops (as DVS-Rule watches them), each with its own ``b``.

The controller keeps b(k-1) and o(k-1) between calls and starts afresh at each episode: when
an observation's ``time`` is not after the last one seen (a reset goes back to the window's
begin) or the batch shape changes. A missing (NaN) reading holds that loop's state.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from dvs_rg.algorithms.rule import downstream_lanes
from dvs_rg.config.controller_settings import MtfcConfig, MtfcSchema  # noqa: F401 (its settings' home)
from dvs_rg.core.errors import check
from dvs_rg.scenario.layout import Layout


class MtfcController:
    """A stateful policy over raw lane readings: writes ``action`` (one limit per controlled
    lane). Picklable; its state is plain tensors."""

    def __init__(self, layout: Layout, v_min: float, v_max: float, config: MtfcConfig | None = None) -> None:
        self.config = config or MtfcConfig()
        c = self.config
        check(v_min < v_max, "v_min", v_min, f"a speed below v_max={v_max}")
        check(c.step is None or c.step <= v_max - v_min, "step", c.step,
              f"null or a step in (0, v_max - v_min = {v_max - v_min:.2f}] m/s")  # fmt: skip
        self.v_min, self.v_max = float(v_min), float(v_max)
        self.num_controlled = len(layout.controlled_lanes)
        if c.variant == "uniform":
            areas = c.areas or [layout.merge_area]
            known = list(layout.areas)
            check(all(a in known for a in areas), "areas", areas, f"areas of the layout: {known}")
            self.watched = [[i for a in areas for i in layout.area_indices(a)]]
        else:
            self.watched = downstream_lanes(layout, c.depth)
            for lane, lanes in zip(layout.controlled_lanes, self.watched, strict=True):
                check(bool(lanes), "controlled lane", lane, "a lane that feeds state lanes downstream")
        self.reset()

    def reset(self) -> None:
        """Forget b(k-1), o(k-1) and the last time: the next call starts an episode."""
        self.b: torch.Tensor | None = None
        self.previous: torch.Tensor | None = None
        self.last_time: torch.Tensor | None = None

    def occupancy(self, occupancy: torch.Tensor) -> torch.Tensor:
        """Each loop's measured occupancy ``[..., loops]`` from readings ``[..., lanes]`` (NaN
        where every watched reading is NaN)."""
        out = []
        for lanes in self.watched:
            o = occupancy[..., lanes]
            if self.config.variant == "uniform":
                out.append(torch.nanmean(o, -1))
            else:
                top = o.nan_to_num(nan=-torch.inf).max(-1).values
                out.append(torch.where(torch.isinf(top), torch.nan, top))
        return torch.stack(out, -1)

    def control(self, o: torch.Tensor, time: torch.Tensor | None = None) -> torch.Tensor:
        """One PI step: the new ``b`` ``[..., loops]`` from the occupancies ``o`` and the
        observations' ``time`` ``[..., 1]`` (None: the same episode goes on)."""
        c = self.config
        o = o.to(torch.float32)
        if self.b is None or self.b.shape != o.shape:
            self.b, self.previous = torch.ones_like(o), o.clone()
            new = torch.zeros(o.shape[:-1] + (1,), dtype=torch.bool)
        elif time is not None and self.last_time is not None and self.last_time.shape == time.shape:
            new = time <= self.last_time
        else:
            new = torch.zeros(o.shape[:-1] + (1,), dtype=torch.bool)
        b = torch.where(new, torch.ones_like(self.b), self.b)
        previous = torch.where(new | self.previous.isnan(), o, self.previous)
        step = c.k_p * (previous - o) + c.k_i * (c.occupancy_target - o)
        b = torch.where(o.isnan(), b, (b + step).clamp(c.b_min, 1.0))
        self.b = b
        self.previous = torch.where(o.isnan(), previous, o)
        if time is not None:
            self.last_time = time.clone()
        return b

    def to_limits(self, b: torch.Tensor) -> torch.Tensor:
        """Limits ``[..., controlled]`` from control signals ``[..., loops]``."""
        c = self.config
        limit = self.v_min + b * (self.v_max - self.v_min)
        if c.step is not None:
            steps = torch.round((limit - self.v_min) / c.step)
            limit = (self.v_min + steps * c.step).clamp(self.v_min, self.v_max)
        if c.variant == "uniform":
            limit = limit.expand(*limit.shape[:-1], self.num_controlled)
        return limit

    def limits(
        self, occupancy: torch.Tensor, speed: torch.Tensor | None = None, time: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Limits ``[..., controlled]`` from readings ``[..., lanes]`` (``speed`` unused)."""
        return self.to_limits(self.control(self.occupancy(occupancy), time))

    def __call__(self, td: TensorDictBase) -> TensorDictBase:  # torchrl matches the name "td"
        time = td.get("time", None)
        limits = self.limits(td["lane_occupancy"], td["lane_speed"], time)
        td["action"] = limits.to(torch.float32).contiguous()
        return td
