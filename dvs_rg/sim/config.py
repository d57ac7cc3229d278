"""Parameters of one simulation episode, checked before SUMO starts."""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields

import numpy as np

from dvs_rg.core.errors import ConfigError, check

REWARD_FORMS = ("gated", "dense")
#: Fields for traffic that differs by seed (added after caches keyed by the repr existed).
_VARYING = (
    "demand_scale_range", "incident_probability", "incident_edge", "incident_duration", "incident_speed",
    "peak_level", "peak_shoulder", "peak_onset", "peak_duration", "peak_ramp", "demand_step",
)  # fmt: skip
#: List-valued fields, checked on their own.
_LISTS = ("controlled_areas", "demand_scale_range", "incident_duration", "peak_level", "peak_shoulder",
          "peak_onset", "peak_duration")  # fmt: skip


@dataclass(frozen=True)
class Incident:
    """One lane of ``edge`` crawls at ``speed`` m/s over ``[start, end)`` s; ``lane_share``
    in [0, 1) picks the lane among the edge's lanes (index ``int(lane_share * lanes)``)."""

    edge: str | None
    start: int
    end: int
    lane_share: float
    speed: float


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
    # -- traffic that differs from seed to seed (a preset where no single plan is best) -----
    #: Each demand seed draws its own demand level, uniform in [low, high] (it replaces
    #: demand_scale); None: every seed at demand_scale.
    demand_scale_range: list[float] | None = None
    #: The share of demand seeds with an incident: one lane of ``incident_edge`` crawls at
    #: ``incident_speed`` for a duration drawn in ``incident_duration`` (s), from a time drawn
    #: in the window. Drawn from the demand seed alone: the same for every controller.
    incident_probability: float = 0.0
    #: The incident's edge; None: the scenario's first throughput edge (after the bottleneck).
    incident_edge: str | None = None
    incident_duration: list[int] = field(default_factory=lambda: [600, 1200])
    incident_speed: float = 1.0
    #: A demand peak that comes and goes at a time drawn per demand seed
    #: (:mod:`dvs_rg.scenario.peak`): the volumes of the hour the window begins in, held flat
    #: and × a trapezoid scale, given on a ``demand_step`` grid. ``peak_level``: the peak's
    #: scale, drawn in [low, high]; None: no peak (the hourly volumes).
    peak_level: list[float] | None = None
    #: The scale off the peak (before and after it), drawn in [low, high].
    peak_shoulder: list[float] = field(default_factory=lambda: [0.5, 0.6])
    #: When the full level starts, drawn in [low, high] whole seconds after window_begin.
    peak_onset: list[int] = field(default_factory=lambda: [600, 3000])
    #: How long the full level lasts, drawn in [low, high] whole seconds.
    peak_duration: list[int] = field(default_factory=lambda: [1800, 3600])
    #: The length (s) of each ramp, up before the onset and down after the full level.
    peak_ramp: int = 300
    #: The demand grid's step (s) under a peak.
    demand_step: int = 300

    def __post_init__(self) -> None:
        from dvs_rg.scenario.road import get_scenario, is_road_file

        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _LISTS or (value is None and "None" in f.type):
                continue
            kind = {"int": int, "float": (int, float), "str": str}[f.type.split(" | ")[0]]
            check(
                isinstance(value, kind) and not isinstance(value, bool),
                f.name,
                value,
                f"a value of type {f.type}",
            )
        spec = get_scenario(self.scenario)
        for key, value in spec.simulation:  # the road's own window: where this config leaves the default
            if getattr(self, key) == _DEFAULTS[key]:
                setattr(self, key, value)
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
        where = f" ({self.scenario})" if is_road_file(self.scenario) else ""
        check(self.window_end <= spec.demand_end, "window_end", self.window_end,
              f"a time within road {spec.name!r}'s demand, which ends at {spec.demand_end} s{where}")  # fmt: skip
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
        if self.demand_scale_range is not None:
            r = self.demand_scale_range
            check(isinstance(r, list | tuple) and len(r) == 2 and all(isinstance(v, int | float) for v in r)
                  and 0 < r[0] < r[1] <= 5, "demand_scale_range", r,
                  "null or [low, high] with 0 < low < high <= 5")  # fmt: skip
            self.demand_scale_range = [float(v) for v in r]
        check(0 <= self.incident_probability <= 1, "incident_probability", self.incident_probability,
              "a share of the demand seeds in [0, 1]")  # fmt: skip
        d = self.incident_duration
        longest = window if self.incident_probability > 0 else math.inf  # no incident: any window
        check(isinstance(d, list | tuple) and len(d) == 2 and all(isinstance(v, int) for v in d)
              and 0 < d[0] <= d[1] <= longest, "incident_duration", d,
              f"[shortest, longest] whole seconds within the window ({window} s)")  # fmt: skip
        self.incident_duration = [int(v) for v in d]
        check(math.isfinite(self.incident_speed) and self.incident_speed > 0, "incident_speed",
              self.incident_speed, "a crawling speed > 0 m/s")  # fmt: skip
        self._check_peak(window)
        self.spec()  # the variant exists for this scenario (an on-ramp to scale, a known driver)
        if self.incident_edge is not None:
            edges = {e for route in (r for o in self.spec().origins for r in o.routes) for e in route.edges}
            check(self.incident_edge in edges, "incident_edge", self.incident_edge,
                  f"null or an edge that traffic uses: {sorted(edges)}")  # fmt: skip

    def _check_peak(self, window: int) -> None:
        def pair(key: str, kind: type, low: float, high: float, allowed: str) -> None:
            r = getattr(self, key)
            check(isinstance(r, list | tuple) and len(r) == 2
                  and all(isinstance(v, kind) and not isinstance(v, bool) for v in r)
                  and low <= r[0] <= r[1] <= high, key, r, allowed)  # fmt: skip
            setattr(self, key, [int(v) for v in r] if kind is int else [float(v) for v in r])

        number = int | float
        if self.peak_level is not None:
            pair("peak_level", number, 1e-9, 5, "null or [low, high] with 0 < low <= high <= 5")
        pair("peak_shoulder", number, 1e-9, 5, "[low, high] with 0 < low <= high <= 5")
        latest = window - 1 if self.peak_level is not None else 10**9  # no peak: any window
        pair("peak_onset", int, 0, latest, f"[low, high] whole seconds after window_begin, in [0, {window - 1}]")
        pair("peak_duration", int, 1, 10**9, "[shortest, longest] whole seconds >= 1")
        check(self.peak_ramp >= 0, "peak_ramp", self.peak_ramp, "a ramp length >= 0 s")
        check(self.demand_step >= 1, "demand_step", self.demand_step, "a grid step >= 1 s")
        if self.peak_level is not None:
            check(self.demand_scale_range is None, "peak_level", self.peak_level,
                  "null while demand_scale_range is set (a seed draws a level or a peak, not both)")  # fmt: skip

    def __repr__(self) -> str:
        """The dataclass repr, without the seed-varying traffic fields while they are at their
        defaults: a config's repr keys the headroom study's episode cache, and the caches
        written before those fields existed stay valid."""
        shown = []
        for f in fields(self):
            value = getattr(self, f.name)
            default = f.default_factory() if f.default_factory is not MISSING else f.default
            if f.name in _VARYING and value == default:
                continue
            shown.append(f"{f.name}={value!r}")
        return f"{type(self).__name__}({', '.join(shown)})"

    def spec(self, seed: int | None = None):
        """The scenario of this config: the named one with its demand and driver variant;
        with ``seed``, at that demand seed's level (:meth:`demand_level`)."""
        from dvs_rg.scenario.road import get_scenario
        from dvs_rg.scenario.variant import scenario_variant

        scale = self.demand_scale if seed is None else self.demand_level(seed)
        profile = None
        if seed is not None and self.peak_level is not None:
            from dvs_rg.scenario.peak import grid_scales

            hours = get_scenario(self.scenario).hours
            profile = (self.demand_step, grid_scales(self.peak(seed), self.demand_step, hours * 3600),
                       self.window_begin // 3600)  # fmt: skip
        return scenario_variant(
            get_scenario(self.scenario), scale, self.onramp_scale,
            self.offramp_share, self.heavy_share, self.driver, profile,
        )  # fmt: skip

    @property
    def seeded_demand(self) -> bool:
        """Whether each demand seed has its own volumes (a drawn level or a drawn peak)."""
        return self.demand_scale_range is not None or self.peak_level is not None

    def peak(self, seed: int):
        """Demand seed ``seed``'s :class:`~dvs_rg.scenario.peak.Peak` (drawn from the seed
        alone, times in simulation seconds), or None without ``peak_level``."""
        if self.peak_level is None:
            return None
        from dvs_rg.scenario.peak import draw_peak

        onset = (self.window_begin + self.peak_onset[0], self.window_begin + self.peak_onset[1])
        return draw_peak(self._draws(seed, 0x9EA4, 4), tuple(self.peak_shoulder), tuple(self.peak_level),
                         onset, tuple(self.peak_duration), self.peak_ramp)  # fmt: skip

    def _draws(self, seed: int, stream: int, n: int) -> np.ndarray:
        return np.random.default_rng(np.random.SeedSequence([int(seed), stream])).random(n)

    def demand_level(self, seed: int) -> float:
        """Demand seed ``seed``'s volume scale: drawn in ``demand_scale_range``, else demand_scale."""
        if self.demand_scale_range is None:
            return self.demand_scale
        low, high = self.demand_scale_range
        return round(low + (high - low) * float(self._draws(seed, 0x5CA1E, 1)[0]), 4)

    def incident(self, seed: int) -> Incident | None:
        """Demand seed ``seed``'s incident, or None (drawn from the seed alone)."""
        if self.incident_probability == 0:
            return None
        happens, when, length, lane = self._draws(seed, 0x1AC1D, 4)
        if happens >= self.incident_probability:
            return None
        shortest, longest = self.incident_duration
        duration = shortest + int(length * (longest - shortest + 1))
        latest = max(self.window_begin, self.window_end - duration)
        start = self.window_begin + int(when * (latest - self.window_begin + 1))
        return Incident(self.incident_edge, start, min(start + duration, self.window_end), float(lane),
                        self.incident_speed)  # fmt: skip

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


#: Each field's default, for the road file's own window (``ScenarioSpec.simulation``).
_DEFAULTS = {f.name: f.default for f in fields(SimConfig) if f.default is not MISSING}
