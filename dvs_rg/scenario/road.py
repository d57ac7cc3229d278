"""A road file: one YAML that describes a freeway section as data (docs/guide/roads.md).

:func:`load_road` reads and checks it and gives the :class:`ScenarioSpec` that the rest of
the package runs; the shipped roads are road files too (``sumo/<name>/road.yaml``). Every
check runs on the files alone, before netconvert or SUMO starts, and a bad road is refused
with one line that names the file, the key and what is allowed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.spec import SUMO_SOURCES, Origin, Route, ScenarioSpec

#: The top-level keys of a road file, and whether each is required.
KEYS = {
    "name": True, "network": True, "vehicle_types": False, "areas": True, "controlled_area": True,
    "bottleneck_area": True, "throughput_edges": True, "demand": True, "vehicle_type": False,
    "heavy_types": False, "road_speed_limit": False, "simulation": False,
}  # fmt: skip
#: The episode settings a road may name (``SimConfig`` fields; the rest stay simulation settings).
SIMULATION = ("window_begin", "window_end", "warmup_begin", "control_interval")
#: A network is its plain-XML sources (netconvert builds it) or a finished ``.net.xml``.
PLAIN = ("nodes", "edges", "connections", "types")
ORIGIN_KEYS = {"name", "routes", "hourly_volumes", "grid_volumes", "grid_step"}
ROUTE_KEYS = {"name", "edges", "share"}


class RoadError(ConfigError):
    """A road file that cannot be run: one line naming the file, the key and what is allowed."""


@dataclass(frozen=True)
class _Edge:
    lanes: int
    start: str | None  # plain XML: its from-node (None for a finished network)
    end: str | None
    successors: frozenset[str] | None  # a finished network's outgoing edges (None: plain XML)


def load_road(path: str | Path) -> ScenarioSpec:
    """The scenario of road file ``path``, checked against its network's files."""
    path = Path(path)
    if not path.is_file():
        raise RoadError(f"{path}: no such road file")
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise RoadError(f"{path}: not YAML ({str(exc).splitlines()[0]})") from None
    road = _Road(path, data)
    return road.spec()


class _Road:
    def __init__(self, path: Path, data: Any) -> None:
        self.path = path
        if not isinstance(data, dict):
            self.fail("(top level)", data, f"a mapping with the keys {sorted(KEYS)}")
        unknown = sorted(set(data) - set(KEYS))
        if unknown:
            self.fail(unknown[0], data[unknown[0]], f"one of the road keys {sorted(KEYS)}")
        for key, required in KEYS.items():
            if required and key not in data:
                self.fail(key, None, "a value (the key is required)")
        self.data = data

    def fail(self, key: str, value: Any, allowed: str) -> None:
        raise RoadError(f"{self.path}: {key}={value!r} is not allowed: {allowed}")

    def file(self, key: str, name: Any) -> str:
        """``name`` as a path relative to the road file, which must exist."""
        if not isinstance(name, str) or not name:
            self.fail(key, name, "a file name, relative to the road file")
        if not (self.path.parent / name).is_file():
            self.fail(key, name, f"an existing file (none at {self.path.parent / name})")
        return name

    # -- the network ----------------------------------------------------------------------
    def network(self) -> tuple[dict[str, str], dict[str, _Edge]]:
        net = self.data["network"]
        if not isinstance(net, dict) or not (set(net) == {"net"} or set(net) == set(PLAIN)):
            self.fail("network", net, f"either {{net: FILE.net.xml}} or the plain-XML sources {list(PLAIN)}")
        files = {kind: self.file(f"network.{kind}", name) for kind, name in net.items()}
        if "net" in files:
            return files, self._net_edges(self.path.parent / files["net"])
        return files, self._plain_edges(self.path.parent / files["edges"], self.path.parent / files["types"])

    def _xml(self, key: str, file: Path) -> ET.Element:
        try:
            return ET.parse(file).getroot()
        except ET.ParseError as exc:
            self.fail(key, file.name, f"a SUMO XML file ({exc})")

    def _plain_edges(self, edges_file: Path, types_file: Path) -> dict[str, _Edge]:
        lanes_of_type = {
            t.get("id"): int(t.get("numLanes", "1"))
            for t in self._xml("network.types", types_file).iter("type")
        }
        out = {}
        for e in self._xml("network.edges", edges_file).iter("edge"):
            lanes = e.get("numLanes")
            count = int(lanes) if lanes is not None else lanes_of_type.get(e.get("type"), 1)
            out[e.get("id")] = _Edge(count, e.get("from"), e.get("to"), None)
        return out

    def _net_edges(self, net_file: Path) -> dict[str, _Edge]:
        root = self._xml("network.net", net_file)
        edges = {e.get("id"): e for e in root.iter("edge") if e.get("function") != "internal"}
        successors: dict[str, set[str]] = {e: set() for e in edges}
        for c in root.iter("connection"):
            if c.get("from") in edges and c.get("to") in edges:
                successors[c.get("from")].add(c.get("to"))
        return {
            id_: _Edge(len(e.findall("lane")), None, None, frozenset(successors[id_]))
            for id_, e in edges.items()
        }

    def edge_list(self, key: str, value: Any, edges: dict[str, _Edge]) -> tuple[str, ...]:
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(key, value, "a list of edge ids")
        for edge in value:
            if edge not in edges:
                self.fail(
                    key, value, f"edges of the network (it has no edge {edge!r}; it has {sorted(edges)})"
                )
        return tuple(value)

    # -- the road -------------------------------------------------------------------------
    def spec(self) -> ScenarioSpec:
        d = self.data
        if not isinstance(d["name"], str) or not d["name"].isidentifier():
            self.fail("name", d["name"], "a name of letters, digits and underscores")
        files, edges = self.network()
        areas = d["areas"]
        if not isinstance(areas, dict) or not areas:
            self.fail(
                "areas", areas, "a mapping of area names to edge lists, in state order (upstream first)"
            )
        area_edges = {}
        for name, listed in areas.items():
            area_edges[str(name)] = self.edge_list(f"areas.{name}", listed, edges)
            if not sum(edges[e].lanes for e in area_edges[str(name)]):
                self.fail(f"areas.{name}", listed, "edges with at least one lane between them")
        order = list(area_edges)
        for key in ("controlled_area", "bottleneck_area"):
            if d[key] not in area_edges:
                self.fail(key, d[key], f"one of the areas {order}")
        if order.index(d["controlled_area"]) >= order.index(d["bottleneck_area"]):
            self.fail("controlled_area", d["controlled_area"],
                      f"an area upstream of the bottleneck {d['bottleneck_area']!r} (areas in state order: {order})")  # fmt: skip
        throughput = self.edge_list("throughput_edges", d["throughput_edges"], edges)
        if not throughput:
            self.fail("throughput_edges", [], "at least one edge")
        demand = d["demand"]
        if isinstance(demand, dict) and set(demand) == {"route_file"}:  # the user's own vehicles
            files["routes"] = self.file("demand.route_file", demand["route_file"])
            origins, routes_end = (), self.route_file(self.path.parent / files["routes"], edges)
            if "vehicle_types" in d:
                self.fail("vehicle_types", d["vehicle_types"], "absent with demand.route_file (its types are the file's)")
        else:
            if not isinstance(demand, dict) or "origins" not in demand:
                self.fail("demand", demand, "a mapping with origins (and optionally onramp_origin, offramp_route), "
                          "or {route_file: FILE.rou.xml}")  # fmt: skip
            extra = sorted(set(demand) - {"origins", "onramp_origin", "offramp_route"})
            if extra:
                self.fail(f"demand.{extra[0]}", demand[extra[0]], "one of origins, onramp_origin, offramp_route")
            origins, routes_end = self.origins(demand["origins"], edges), None
            if "vehicle_types" not in d:
                self.fail("vehicle_types", None, "a vehicle types file (required with demand.origins)")
            files["vtypes"] = self.file("vehicle_types", d["vehicle_types"])
        spec = ScenarioSpec(
            name=d["name"],
            source_dir=self.path.parent,
            areas=area_edges,
            controlled_area=d["controlled_area"],
            merge_area=d["bottleneck_area"],
            throughput_edges=throughput,
            origins=origins,
            vehicle_type=d.get("vehicle_type", "mix"),
            onramp_origin=demand.get("onramp_origin"),
            offramp_route=demand.get("offramp_route"),
            heavy_types=tuple(d.get("heavy_types", ())),
            road_speed_limit=d.get("road_speed_limit", 33.33),
            files=files,
            routes_end=routes_end,
            simulation=self.simulation(d.get("simulation", {})),
        )
        if not spec.own_routes:
            self.check_vehicles(spec)
        return spec

    def origins(self, value: Any, edges: dict[str, _Edge]) -> tuple[Origin, ...]:
        if not isinstance(value, list) or not value:
            self.fail("demand.origins", value, "a non-empty list of origins")
        out, spans = [], set()
        for i, o in enumerate(value):
            key = f"demand.origins[{i}]"
            if not isinstance(o, dict) or not {"name", "routes"} <= set(o) or set(o) - ORIGIN_KEYS:
                self.fail(
                    key,
                    o,
                    f"a mapping of {sorted(ORIGIN_KEYS)} with name, routes and hourly_volumes or grid_volumes",
                )
            hourly, grid = o.get("hourly_volumes"), o.get("grid_volumes")
            if (hourly is None) == (grid is None):
                self.fail(key, o["name"], "an origin with hourly_volumes or grid_volumes (one of them)")
            volumes = hourly if hourly is not None else grid
            if (
                not isinstance(volumes, list)
                or not volumes
                or not all(isinstance(v, int | float) and not isinstance(v, bool) and v >= 0 for v in volumes)
            ):
                self.fail(f"{key}.{'hourly_volumes' if hourly is not None else 'grid_volumes'}", volumes,
                          "a non-empty list of volumes >= 0 veh/h")  # fmt: skip
            step = o.get("grid_step", 300)
            if not isinstance(step, int) or step <= 0 or (grid is not None and 3600 % step):
                self.fail(f"{key}.grid_step", step, "a whole number of seconds > 0 that divides 3600")
            spans.add(3600 * len(volumes) if hourly is not None else step * len(volumes))
            routes = tuple(
                self.route(f"{key}.routes[{j}]", r, edges) for j, r in enumerate(o["routes"] or [])
            )
            if not routes:
                self.fail(f"{key}.routes", o["routes"], "a non-empty list of routes")
            if hourly is not None:
                out.append(Origin(o["name"], tuple(hourly), routes))
            else:  # the hourly volumes of a grid origin: its hours' means (their count sets the hours)
                per_hour = 3600 // step
                hours = tuple(sum(grid[h * per_hour : (h + 1) * per_hour]) / per_hour
                              for h in range(-(-len(grid) // per_hour)))  # fmt: skip
                out.append(Origin(o["name"], hours, routes, tuple(grid), step))
        if len(spans) > 1:
            self.fail("demand.origins", sorted(spans), "origins whose volumes cover the same time span (s)")
        return tuple(out)

    def route(self, key: str, value: Any, edges: dict[str, _Edge]) -> Route:
        if not isinstance(value, dict) or set(value) != ROUTE_KEYS:
            self.fail(key, value, f"a mapping of {sorted(ROUTE_KEYS)}")
        listed = self.edge_list(f"{key}.edges", value["edges"], edges)
        for a, b in zip(listed[:-1], listed[1:], strict=True):
            ea = edges[a]
            joined = b in ea.successors if ea.successors is not None else ea.end == edges[b].start
            if not joined:
                self.fail(
                    f"{key}.edges", list(listed), f"a connected route (edge {a!r} does not lead to {b!r})"
                )
        share = value["share"]
        if not isinstance(share, int | float) or isinstance(share, bool) or share <= 0:
            self.fail(f"{key}.share", share, "a share > 0")
        return Route(value["name"], listed, share)

    def simulation(self, value: Any) -> tuple[tuple[str, int], ...]:
        if not isinstance(value, dict):
            self.fail("simulation", value, f"a mapping of some of {list(SIMULATION)} to seconds")
        for key, seconds in value.items():
            if key not in SIMULATION:
                self.fail(f"simulation.{key}", seconds, f"one of {list(SIMULATION)} (other settings: env.sim)")
            if not isinstance(seconds, int) or isinstance(seconds, bool) or seconds < 0:
                self.fail(f"simulation.{key}", seconds, "a whole number of seconds >= 0")
        return tuple(value.items())

    def route_file(self, file: Path, edges: dict[str, _Edge]) -> float:
        """Check a user's route file's routes against the network; its last departure (s)."""
        key, root = "demand.route_file", self._xml("demand.route_file", file)
        for i, route in enumerate(root.iter("route")):
            if route.get("edges"):
                named = {"name": route.get("id"), "share": 1, "edges": route.get("edges").split()}
                self.route(f"{key} route {route.get('id') or i}", named, edges)
        ends = []
        for element in root:
            if element.tag not in ("vehicle", "trip", "flow"):
                continue
            for end in ("from", "to"):
                if element.get(end) is not None and element.get(end) not in edges:
                    self.fail(key, file.name, f"a route file over the network's edges ({element.tag} "
                              f"{element.get('id')!r} has {end}={element.get(end)!r})")  # fmt: skip
            attribute = "end" if element.tag == "flow" else "depart"
            try:
                ends.append(float(element.get(attribute)))
            except (TypeError, ValueError):
                self.fail(key, file.name, f"departures in seconds ({element.tag} {element.get('id')!r} has "
                          f"{attribute}={element.get(attribute)!r})")  # fmt: skip
        if not ends:
            self.fail(key, file.name, "a route file with at least one vehicle, trip or flow")
        return max(ends)

    def check_vehicles(self, spec: ScenarioSpec) -> None:
        root = self._xml("vehicle_types", spec.source("vtypes"))
        ids = {t.get("id") for t in root.iter("vType")} | {
            d.get("id") for d in root.iter("vTypeDistribution")
        }
        if spec.vehicle_type not in ids:
            self.fail(
                "vehicle_type",
                spec.vehicle_type,
                f"a vType or vTypeDistribution of the vehicle types file {sorted(ids)}",
            )
        for heavy in spec.heavy_types:
            if heavy not in ids:
                self.fail(
                    "heavy_types", list(spec.heavy_types), f"vTypes of the vehicle types file {sorted(ids)}"
                )


#: The roads the package ships: ``sumo/<name>/road.yaml``.
SCENARIOS: tuple[str, ...] = ("merge", "lanedrop")
_LOADED: dict[str, ScenarioSpec] = {}


def is_road_file(name: str) -> bool:
    """Whether ``scenario=name`` names a road file (a path ending in .yaml or .yml)."""
    return name.endswith((".yaml", ".yml"))


def get_scenario(name: str) -> ScenarioSpec:
    """The scenario called ``name`` (a shipped road) or of the road file at path ``name``,
    read and checked once per process; a clear error lists the shipped ones."""
    if name in SCENARIOS:
        path = SUMO_SOURCES / name / "road.yaml"
    elif is_road_file(name):
        path = Path(name).expanduser().resolve()
    else:
        raise ConfigError(
            f"scenario={name!r} is not allowed: a shipped road {sorted(SCENARIOS)} or the path of a road "
            "file (.yaml; docs/guide/roads.md)"
        )
    key = f"{path}:{path.stat().st_mtime_ns if path.exists() else 0}"
    if key not in _LOADED:
        _LOADED[key] = load_road(path)
    return _LOADED[key]
