"""The settings of the controllers that do not learn, and the ``algo`` schemas that add them
to a controller's run settings: plain dataclasses, so that a config is composed and checked
before torch loads (the controllers themselves are :mod:`dvs_rg.algorithms.rule` and
:mod:`dvs_rg.algorithms.mtfc`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dvs_rg.config.algo_configs import ControllerConfig
from dvs_rg.core.errors import check


@dataclass
class RuleConfig:
    """Thresholds and limits of DVS-Rule."""

    occupancy_high: float = 0.25
    occupancy_mid: float = 0.12
    flow_high: float = 1600.0  # veh/h/lane
    v_low: float = 17.88  # 40 mph
    v_mid: float = 24.59  # 55 mph
    #: Mean vehicle length plus gap (m) for the flow estimate (Table I: 0.2·8 + 0.8·3.5 + 2.5).
    effective_length: float = 6.9
    depth: int = 2

    def __post_init__(self) -> None:
        check(0 < self.occupancy_mid <= self.occupancy_high <= 1, "occupancy_mid", self.occupancy_mid,
              f"0 < occupancy_mid <= occupancy_high={self.occupancy_high} <= 1")  # fmt: skip
        check(self.flow_high > 0, "flow_high", self.flow_high, "> 0 veh/h")
        check(0 < self.v_low <= self.v_mid, "v_low", self.v_low, f"0 < v_low <= v_mid={self.v_mid}")
        check(self.effective_length > 0, "effective_length", self.effective_length, "> 0 m")
        check(self.depth >= 1, "depth", self.depth, ">= 1 hop")


@dataclass
class RuleSchema(RuleConfig, ControllerConfig):
    """``algo`` for DVS-Rule (``conf/algo/rule.yaml``): its thresholds beside the run settings
    of a controller (``algo.occupancy_high=0.3``)."""

    NAMES: ClassVar[tuple[str, ...]] = ("rule",)
    SCHEMA: ClassVar[str] = "rule_schema"
    name: str = "rule"

    def __post_init__(self) -> None:
        ControllerConfig.__post_init__(self)
        RuleConfig.__post_init__(self)


MTFC_VARIANTS = ("uniform", "lanes")


@dataclass
class MtfcConfig:
    """Gains, target and limits of MTFC. The defaults are starting values to be tuned: with
    no control the merge area's interval occupancy runs about 0.1-0.3."""

    #: "uniform" (one loop, one limit for all controlled lanes) or "lanes" (one per lane).
    variant: str = "uniform"
    #: The critical occupancy the loop holds the bottleneck at (fraction).
    occupancy_target: float = 0.18
    #: Proportional gain on the occupancy's change (per unit of occupancy).
    k_p: float = 2.0
    #: Integral gain on the error against the target (per unit of occupancy and interval).
    k_i: float = 0.5
    #: The lowest control signal: limits stay at or above v_min + b_min · (v_max - v_min).
    b_min: float = 0.0
    #: "uniform": the bottleneck's state areas; None: the layout's merge area.
    areas: list[str] | None = None
    #: "lanes": hops of the lane graph downstream of each controlled lane.
    depth: int = 2
    #: Post limits in steps of this size (m/s) from v_min; None: continuous.
    step: float | None = None

    def __post_init__(self) -> None:
        check(self.variant in MTFC_VARIANTS, "variant", self.variant, f"one of {MTFC_VARIANTS}")
        check(0 < self.occupancy_target < 1, "occupancy_target", self.occupancy_target,
              "an occupancy fraction in (0, 1)")  # fmt: skip
        check(self.k_p >= 0, "k_p", self.k_p, "a gain >= 0")
        check(self.k_i > 0, "k_i", self.k_i, "a gain > 0 (the integral term holds the target)")
        check(0 <= self.b_min < 1, "b_min", self.b_min, "a control signal in [0, 1)")
        check(self.depth >= 1, "depth", self.depth, ">= 1 hop")
        check(self.step is None or self.step > 0, "step", self.step, "null (continuous) or a step > 0 m/s")
        if self.areas is not None:
            check(isinstance(self.areas, list | tuple) and len(self.areas) > 0
                  and all(isinstance(a, str) for a in self.areas) and len(set(self.areas)) == len(self.areas),
                  "areas", self.areas, "null (the merge area) or a non-empty list of distinct area names")  # fmt: skip
            self.areas = list(self.areas)


@dataclass
class MtfcSchema(MtfcConfig, ControllerConfig):
    """``algo`` for MTFC (``conf/algo/mtfc.yaml``): its gains and target beside the run
    settings of a controller (``algo.k_p=1.5``)."""

    NAMES: ClassVar[tuple[str, ...]] = ("mtfc",)
    SCHEMA: ClassVar[str] = "mtfc_schema"
    name: str = "mtfc"

    def __post_init__(self) -> None:
        ControllerConfig.__post_init__(self)
        MtfcConfig.__post_init__(self)


SWITCH_READINGS = ("occupancy", "speed")


@dataclass
class SwitchConfig:
    """A switching feedback reference (:mod:`dvs_rg.algorithms.switch`): it posts ``plan``
    while a lane reading says the bottleneck is loaded and v_max otherwise, with hysteresis
    and a minimum hold. Occupancy (a fraction) switches on at ``on`` or above and off at
    ``off`` or below (``off < on``); speed (m/s) switches on at ``on`` or below and off at
    ``off`` or above (``off > on``)."""

    #: The reading: the mean "occupancy" or "speed" of the watched lanes over the interval.
    reading: str = "occupancy"
    on: float = 0.05
    off: float = 0.035
    #: Intervals a switch holds before the next one may come (>= 1).
    min_hold: int = 4
    #: The limits (m/s, one per controlled lane) while on; None: v_min on every lane.
    plan: list[float] | None = None
    #: The state areas whose lanes are watched; None: every state lane (all lie upstream
    #: of the bottleneck's end).
    areas: list[str] | None = None

    def __post_init__(self) -> None:
        check(self.reading in SWITCH_READINGS, "reading", self.reading, f"one of {SWITCH_READINGS}")
        if self.reading == "occupancy":
            check(0 < self.on <= 1, "on", self.on, "an occupancy fraction in (0, 1]")
            check(0 <= self.off < self.on, "off", self.off, f"an occupancy in [0, on={self.on}) (hysteresis)")
        else:
            check(self.on > 0, "on", self.on, "a speed > 0 m/s")
            check(self.off > self.on, "off", self.off, f"a speed above on={self.on} m/s (hysteresis)")
        check(isinstance(self.min_hold, int) and self.min_hold >= 1, "min_hold", self.min_hold,
              "a whole number of intervals >= 1")  # fmt: skip
        if self.plan is not None:
            check(isinstance(self.plan, list | tuple) and len(self.plan) > 0
                  and all(isinstance(v, int | float) and v > 0 for v in self.plan), "plan", self.plan,
                  "null (v_min on every lane) or a list of limits > 0 m/s, one per controlled lane")  # fmt: skip
            self.plan = [float(v) for v in self.plan]
        if self.areas is not None:
            check(isinstance(self.areas, list | tuple) and len(self.areas) > 0
                  and all(isinstance(a, str) for a in self.areas), "areas", self.areas,
                  "null (every state lane) or a non-empty list of area names")  # fmt: skip
            self.areas = list(self.areas)


#: The box the headroom study tunes MTFC's target and gains in.
MTFC_SPACE = {"occupancy_target": (0.05, 0.5), "k_p": (0.0, 10.0), "k_i": (0.01, 5.0), "b_min": (0.0, 0.9)}


def mtfc_search_space(v_min: float, v_max: float, lanes: int, config: MtfcConfig) -> tuple[dict, dict]:
    """A tuner's box for MTFC (:data:`MTFC_SPACE`) and its start: the variant's own
    settings, moved into the box."""
    del v_min, v_max, lanes  # the gains do not depend on the limits or the lane count
    x0 = {k: float(min(max(getattr(config, k), lo), hi)) for k, (lo, hi) in MTFC_SPACE.items()}
    return dict(MTFC_SPACE), x0


def mtfc_settings(params: dict, lanes: int) -> dict:
    """The :class:`MtfcConfig` values of a point of :func:`mtfc_search_space` (the point itself)."""
    del lanes
    return dict(params)


def switch_search_space(v_min: float, v_max: float, lanes: int, config: SwitchConfig | None = None) -> tuple[dict, dict]:
    """A tuner's box and start for the switching reference: ``on``, ``off_share`` (``off``
    as a share of ``on``) and each lane of its plan (``lane0``, ...)."""
    del config  # the start is fixed: a low threshold and the slowest plan
    names = [f"lane{j}" for j in range(lanes)]
    space = {"on": (0.02, 0.3), "off_share": (0.3, 0.95), **{k: (v_min, v_max) for k in names}}
    return space, {"on": 0.05, "off_share": 0.7, **{k: v_min for k in names}}


def switch_settings(params: dict, lanes: int) -> dict:
    """The :class:`SwitchConfig` values of a point of :func:`switch_search_space`."""
    on = round(params["on"], 4)
    return {"on": on, "off": round(on * params["off_share"], 4), "plan": [round(params[f"lane{j}"], 4) for j in range(lanes)]}


@dataclass
class SwitchSchema(SwitchConfig, ControllerConfig):
    """``algo`` for the switching reference (``conf/algo/switch.yaml``): its reading,
    thresholds, hold and plan beside the run settings of a controller (``algo.on=0.08``)."""

    NAMES: ClassVar[tuple[str, ...]] = ("switch",)
    SCHEMA: ClassVar[str] = "switch_schema"
    name: str = "switch"

    def __post_init__(self) -> None:
        ControllerConfig.__post_init__(self)
        SwitchConfig.__post_init__(self)
