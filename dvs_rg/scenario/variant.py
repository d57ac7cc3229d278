"""A scenario of the family: a base scenario with its demand and drivers varied.

The variants are plain config values (``SimConfig``): the demand scale, the on-ramp
volume scale, the off-ramp share, the heavy-vehicle share and a named driver model.
Each gives a distinct :class:`ScenarioSpec`, hence its own demand and warm-up cache keys;
the defaults give the base scenario unchanged (same keys, same episodes).
"""

from __future__ import annotations

from dataclasses import replace

from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.spec import Origin, Route, ScenarioSpec

#: Car-following variants (vType attributes set on every type of the mix).
#: ``paper``: the paper's Table I (Krauss and IDM). ``eidm``: SUMO's Extended IDM
#: (Salles, Kaufmann and Reuss 2020), whose drive-off from a standstill is calibrated on
#: measured trajectories: vehicles leave a queue more slowly than they follow in moving
#: traffic, which gives the capacity drop at bottlenecks that Krauss and IDM lack.
#: Lane changers are made more assertive at the same time (``lcAssertive`` 1.5, SUMO's
#: documented knob for accepting smaller gaps), as in dense merging.
DRIVERS: dict[str, dict[str, str]] = {
    "paper": {},
    "eidm": {"carFollowModel": "EIDM", "lcAssertive": "1.5"},
}


def scenario_variant(
    spec: ScenarioSpec,
    demand_scale: float = 1.0,
    onramp_scale: float = 1.0,
    offramp_share: float | None = None,
    heavy_share: float | None = None,
    driver: str = "paper",
    profile: tuple[int, tuple[float, ...], int] | None = None,
) -> ScenarioSpec:
    """``spec`` with every volume × ``demand_scale``, its on-ramp's × ``onramp_scale``, its
    off-ramp route's share set to ``offramp_share``, the heavy types' total probability set
    to ``heavy_share`` and the driver model ``driver`` (a key of :data:`DRIVERS`).

    ``profile`` ``(step, scales, hour)``: each origin's volumes become a grid of ``step`` s,
    cell i at its (scaled) volume of hour ``hour`` × ``scales[i]`` (a peak within the hour)."""
    if onramp_scale != 1.0 and spec.onramp_origin is None:
        raise ConfigError(
            f"onramp_scale={onramp_scale!r} is not allowed: scenario {spec.name!r} has no on-ramp (use 1.0)"
        )
    if offramp_share is not None and spec.offramp_route is None:
        raise ConfigError(
            f"offramp_share={offramp_share!r} is not allowed: scenario {spec.name!r} has no off-ramp (use null)"
        )
    if heavy_share is not None and not spec.heavy_types:
        raise ConfigError(
            f"heavy_share={heavy_share!r} is not allowed: scenario {spec.name!r} names no heavy types"
        )
    if driver not in DRIVERS:
        raise ConfigError(f"driver={driver!r} is not allowed: one of {sorted(DRIVERS)}")
    if spec.own_routes:  # its vehicles, types and times are the route file's, as they are
        varied = {"demand_scale": (demand_scale, 1.0), "driver": (driver, "paper")}
        if profile is not None:
            varied["peak_level"] = ("set", None)
        for key, (value, same) in varied.items():
            if value != same:
                raise ConfigError(f"{key}={value!r} is not allowed: road {spec.name!r} brings its own route file "
                                  f"(demand.route_file), which is run as it is (use {same!r})")  # fmt: skip
        return spec
    origins = tuple(_origin(o, spec, demand_scale, onramp_scale, offramp_share) for o in spec.origins)
    if profile is not None:
        step, scales, hour = profile
        if not 0 <= hour < spec.hours:
            raise ConfigError(f"a profile on hour {hour} is not allowed: scenario {spec.name!r} has hours "
                              f"0-{spec.hours - 1}")  # fmt: skip
        origins = tuple(
            replace(
                o,
                grid_volumes=tuple(round(o.hourly_volumes[hour] * s, 4) for s in scales),
                grid_step=int(step),
            )
            for o in origins
        )
    return replace(spec, origins=origins, heavy_share=heavy_share, driver=driver)


def _origin(origin: Origin, spec: ScenarioSpec, scale: float, onramp: float, offramp: float | None) -> Origin:
    factor = scale * (onramp if origin.name == spec.onramp_origin else 1.0)
    volumes = tuple(v * factor for v in origin.hourly_volumes) if factor != 1.0 else origin.hourly_volumes
    routes = origin.routes
    names = [r.name for r in routes]
    if offramp is not None and spec.offramp_route in names:
        rest = sum(r.share for r in routes if r.name != spec.offramp_route)
        routes = tuple(
            Route(
                r.name, r.edges, offramp if r.name == spec.offramp_route else (1.0 - offramp) * r.share / rest
            )
            for r in routes
        )
    return replace(origin, hourly_volumes=volumes, routes=routes)
