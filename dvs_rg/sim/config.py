"""Parameters of one simulation episode, checked before SUMO starts."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from dvs_rg.errors import ConfigError, check

REWARD_FORMS = ("gated", "dense")


@dataclass
class SimConfig:
    """What an episode simulates and how it is scored (defaults: docs/SCENARIO.md, docs/METRICS.md)."""

    scenario: str = "merge"
    #: The episode's window [window_begin, window_end) in simulation seconds.
    window_begin: int = 3000
    window_end: int = 5400
    #: The network is filled from this time on, once per demand seed, and saved one
    #: control interval before the window.
    warmup_begin: int = 2700
    #: Seconds per decision; must divide the window.
    control_interval: int = 30
    #: Bounds of the posted limits (m/s): 12.88-30.76 m/s is 46-111 km/h, 5-mph steps.
    v_min: float = 12.88
    v_max: float = 30.76
    #: Reward: the merge-area speed below which the efficiency term is 0 (m/s).
    v_c_min: float = 5.0
    #: Reward: time-to-collision threshold (s) for a potential collision.
    ttc_threshold: float = 3.0
    #: "gated" (paper Eq. 5, the default and the one reported) or "dense" (no gate).
    reward_form: str = "gated"
    #: SUMO's --time-to-teleport; -1 disables teleporting (stuck vehicles stay).
    time_to_teleport: int = -1
    #: How far (m) ahead of a lane's front vehicle its leader is searched for TTC.
    leader_lookahead: float = 250.0
    #: Areas whose lanes get one limit each, in action order; None: the scenario's
    #: controlled area (DSA). TD3LVSL controls ["MI", "DSA", "AA"]: 15 limits.
    controlled_areas: list[str] | None = None
    # -- the scenario family (dvs_rg/scenario/variant.py); defaults: the scenario as it is --
    #: Every origin's hourly volumes × this.
    demand_scale: float = 1.0
    #: The on-ramp's volumes × this (on top of demand_scale).
    onramp_scale: float = 1.0
    #: The off-ramp route's share of the mainline; None: the scenario's (0.25 on the merge).
    offramp_share: float | None = None
    #: The heavy vehicles' share of the mix; None: the scenario's (0.2 on the merge).
    heavy_share: float | None = None
    #: Driver model: "paper" (Table I) or "eidm" (a capacity-drop variant, never the default).
    driver: str = "paper"

    def __post_init__(self) -> None:
        from dvs_rg.scenario.spec import get_scenario

        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "controlled_areas" or (value is None and "None" in f.type):
                continue
            kind = {"int": int, "float": (int, float), "str": str}[f.type.split(" | ")[0]]
            check(
                isinstance(value, kind) and not isinstance(value, bool),
                f.name,
                value,
                f"a value of type {f.type}",
            )
        spec = get_scenario(self.scenario)
        if self.controlled_areas is not None:
            areas = list(spec.areas)
            check(
                isinstance(self.controlled_areas, list | tuple)
                and len(self.controlled_areas) > 0
                and all(a in areas for a in self.controlled_areas)
                and len(set(self.controlled_areas)) == len(self.controlled_areas),
                "controlled_areas",
                self.controlled_areas,
                f"null or a non-empty list of distinct areas of {self.scenario!r}: {areas}",
            )
            self.controlled_areas = list(self.controlled_areas)
        check(self.window_begin >= 0, "window_begin", self.window_begin, "a time >= 0 s")
        check(
            self.window_end > self.window_begin,
            "window_end",
            self.window_end,
            f"a time after window_begin={self.window_begin}",
        )
        check(
            isinstance(self.control_interval, int) and self.control_interval >= 1,
            "control_interval",
            self.control_interval,
            "a whole number of seconds >= 1",
        )
        window = self.window_end - self.window_begin
        check(
            window % self.control_interval == 0,
            "control_interval",
            self.control_interval,
            f"a divisor of the window length {window} s ({self.window_begin}-{self.window_end})",
        )
        lead_in = self.window_begin - self.control_interval
        check(
            0 <= self.warmup_begin <= lead_in,
            "warmup_begin",
            self.warmup_begin,
            f"a time in [0, window_begin - control_interval = {lead_in}]: vehicles must be on the road",
        )
        for key in ("v_min", "v_max", "v_c_min", "ttc_threshold", "leader_lookahead"):
            value = getattr(self, key)
            check(math.isfinite(value) and value > 0, key, value, "a finite number > 0")
        check(
            self.v_min < self.v_max,
            "v_min",
            self.v_min,
            f"a speed below v_max={self.v_max} (v_min < v_max)",
        )
        check(self.reward_form in REWARD_FORMS, "reward_form", self.reward_form, f"one of {REWARD_FORMS}")
        check(
            self.time_to_teleport == -1 or self.time_to_teleport > 0,
            "time_to_teleport",
            self.time_to_teleport,
            "-1 (off) or a number of seconds > 0",
        )

        for key in ("demand_scale", "onramp_scale"):
            value = getattr(self, key)
            check(math.isfinite(value) and 0 < value <= 5, key, value, "a scale in (0, 5]")
        for key in ("offramp_share", "heavy_share"):
            value = getattr(self, key)
            check(value is None or 0 <= value <= 1, key, value, "null (the scenario's) or a share in [0, 1]")
        self.spec()  # the variant exists for this scenario (an on-ramp to scale, a known driver)

    def spec(self):
        """The scenario of this config: the named one with its demand and driver variant."""
        from dvs_rg.scenario.spec import get_scenario
        from dvs_rg.scenario.variant import scenario_variant

        return scenario_variant(
            get_scenario(self.scenario), self.demand_scale, self.onramp_scale,
            self.offramp_share, self.heavy_share, self.driver,
        )  # fmt: skip

    def controlled(self, default: str) -> tuple[str, ...]:
        """The controlled areas; ``default`` (the scenario's) when none are set."""
        return tuple(self.controlled_areas) if self.controlled_areas else (default,)

    @property
    def steps_per_episode(self) -> int:
        return (self.window_end - self.window_begin) // self.control_interval


_dataclass_init = SimConfig.__init__


def _checked_init(self: SimConfig, *args: object, **values: object) -> None:
    allowed = sorted(f.name for f in fields(SimConfig))
    for key in values:
        if key not in allowed:
            raise ConfigError(f"unknown simulation parameter {key!r}: allowed keys are {allowed}")
    _dataclass_init(self, *args, **values)


_checked_init.__doc__ = _dataclass_init.__doc__
#: ``SimConfig(vmax=30)`` names the unknown key (a ConfigError) rather than a bare TypeError.
SimConfig.__init__ = _checked_init  # type: ignore[method-assign]


def sim_config(**values: object) -> SimConfig:
    """A :class:`SimConfig` from keyword values; an unknown key is named with the allowed ones."""
    return SimConfig(**values)
