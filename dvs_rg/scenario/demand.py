"""Demand: one route file per seed, with Poisson hourly volumes (docs/SCENARIO.md)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dvs_rg.core.files import atomic_write_text, cache_dir, content_hash
from dvs_rg.scenario.spec import ScenarioSpec

DEMAND_VERSION = "1"


@dataclass(frozen=True)
class Departure:
    """One vehicle of the demand."""

    time: float
    origin: str
    route: str


def sample_departures(spec: ScenarioSpec, seed: int, end: float | None = None) -> list[Departure]:
    """Departures of ``spec``'s demand for ``seed``, sorted by time, up to ``end`` seconds.

    For each origin and hour the count is Poisson with the hourly volume as mean, the times
    are uniform within the hour and each vehicle's route is drawn with the routes' shares.
    An origin with ``grid_volumes`` draws the same way per cell of its grid: a Poisson count
    with mean ``volume · grid_step / 3600``, uniform times within the cell.
    """
    rng = np.random.default_rng(seed)
    departures: list[Departure] = []
    for origin in spec.origins:
        names = [r.name for r in origin.routes]
        shares = np.array([r.share for r in origin.routes], dtype=float)
        for begin, length, volume in _cells(origin):
            count = int(rng.poisson(volume if length == 3600.0 else volume * length / 3600.0))
            times = np.round(begin + rng.uniform(0.0, length, size=count), 2)
            routes = rng.choice(len(names), size=count, p=shares / shares.sum())
            departures += [
                Departure(float(t), origin.name, names[r]) for t, r in zip(times, routes, strict=True)
            ]
    departures.sort(key=lambda d: (d.time, d.origin, d.route))
    if end is not None:
        departures = [d for d in departures if d.time < end]
    return departures


def _cells(origin) -> list[tuple[float, float, float]]:
    """``(begin s, length s, volume veh/h)`` of each cell of ``origin``'s demand."""
    if origin.grid_volumes is None:
        return [(hour * 3600.0, 3600.0, v) for hour, v in enumerate(origin.hourly_volumes)]
    step = float(origin.grid_step)
    return [(i * step, step, v) for i, v in enumerate(origin.grid_volumes)]


def expected_departures(spec: ScenarioSpec, begin: float, end: float) -> float:
    """The mean number of departures of ``spec``'s demand in ``[begin, end)`` s (all origins)."""
    total = 0.0
    for origin in spec.origins:
        for start, length, volume in _cells(origin):
            overlap = max(0.0, min(end, start + length) - max(begin, start))
            total += volume * overlap / 3600.0
    return total


def vehicle_types(spec: ScenarioSpec) -> ET.Element:
    """The scenario's vehicle-type file, with its variant's heavy share and driver model."""
    from dvs_rg.scenario.variant import DRIVERS

    root = ET.parse(spec.source("vtypes")).getroot()
    vtypes = list(root.iter("vType"))
    if spec.heavy_share is not None:
        heavy = [t for t in vtypes if t.get("id") in spec.heavy_types]
        light = [t for t in vtypes if t.get("id") not in spec.heavy_types]
        for group, total in ((heavy, spec.heavy_share), (light, 1.0 - spec.heavy_share)):
            mass = sum(float(t.get("probability", "1")) for t in group)
            for t in group:
                share = float(t.get("probability", "1")) / mass if mass else 1.0 / len(group)
                t.set("probability", f"{total * share:.6g}")
    for t in vtypes:
        for key, value in DRIVERS[spec.driver].items():
            t.set(key, value)
    return root


def route_xml(spec: ScenarioSpec, departures: list[Departure]) -> str:
    """A SUMO route file: the scenario's vehicle types, its routes, then the vehicles."""
    vtypes = vehicle_types(spec)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', "<routes>"]
    for element in vtypes:
        lines.append("    " + ET.tostring(element, encoding="unicode").strip())
    for origin in spec.origins:
        for route in origin.routes:
            lines.append(f'    <route id="{route.name}" edges="{" ".join(route.edges)}"/>')
    for i, d in enumerate(departures):
        lines.append(
            f'    <vehicle id="{d.origin}.{i}" type="{spec.vehicle_type}" route="{d.route}" '
            f'depart="{d.time:.2f}" departLane="random" departSpeed="max"/>'
        )
    lines.append("</routes>\n")
    return "\n".join(lines)


def build_demand(spec: ScenarioSpec, seed: int, out: Path | None = None) -> Path:
    """Path of the route file for ``seed`` (cached by scenario, seed and generator version); a
    road with its own route file: that file, the same for every seed (cached by its content)."""
    if spec.own_routes:
        key = content_hash([spec.source("routes"), "own-routes-v1"])
        path = Path(out) if out is not None else cache_dir() / "demand" / key / f"{spec.name}.rou.xml"
        if out is not None or not path.exists():
            atomic_write_text(path, spec.source("routes").read_text())
        return path
    parts = [spec.source("vtypes"), repr(spec.origins), str(seed), DEMAND_VERSION]
    if spec.heavy_share is not None or spec.driver != "paper":  # the paper's keys stay as they were
        parts.append(f"heavy={spec.heavy_share} driver={spec.driver}")
    key = content_hash(parts)
    path = Path(out) if out is not None else cache_dir() / "demand" / key / f"{spec.name}.rou.xml"
    if out is not None or not path.exists():
        atomic_write_text(path, route_xml(spec, sample_departures(spec, seed)))
    return path
