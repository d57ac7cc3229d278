"""What a scenario is made of: its XML sources, its areas, its demand.

A :class:`ScenarioSpec` is plain data; everything else (the network file, the route files,
the lane layout) is derived from it. It is read from a road file (:func:`dvs_rg.scenario.road.get_scenario`):
the shipped roads' are ``sumo/<name>/road.yaml``, and ``scenario=PATH/road.yaml`` runs any other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

#: The repository's ``sumo/`` folder, which holds one sub-folder of XML sources per scenario.
SUMO_SOURCES = Path(__file__).resolve().parents[2] / "sumo"


@dataclass(frozen=True)
class Route:
    """A route and the share of its origin's volume that takes it."""

    name: str
    edges: tuple[str, ...]
    share: float


@dataclass(frozen=True)
class Origin:
    """Vehicles entering at one place: hourly mean volumes and the routes they take; or,
    where ``grid_volumes`` is set, mean volumes (veh/h) on a grid of ``grid_step`` s from
    time 0 instead of the hourly ones (a demand that changes within the hour)."""

    name: str
    hourly_volumes: tuple[float, ...]
    routes: tuple[Route, ...]
    grid_volumes: tuple[float, ...] | None = None
    grid_step: int = 300

    def __repr__(self) -> str:
        """The dataclass repr, without the grid while there is none: the repr keys the demand
        cache, and the route files cached before the grid existed keep their keys."""
        text = f"Origin(name={self.name!r}, hourly_volumes={self.hourly_volumes!r}, routes={self.routes!r}"
        if self.grid_volumes is not None:
            text += f", grid_volumes={self.grid_volumes!r}, grid_step={self.grid_step!r}"
        return text + ")"


@dataclass(frozen=True)
class ScenarioSpec:
    """A scenario: sources, the state areas (name → edges), the controlled area, demand."""

    name: str
    source_dir: Path
    #: Paper areas in state order, each with the edges whose lanes it holds.
    areas: dict[str, tuple[str, ...]]
    #: The area whose lanes get one speed limit each.
    controlled_area: str
    #: The area whose speeds make the efficiency reward (the bottleneck).
    merge_area: str
    #: Edges whose entering vehicles count as bottleneck throughput.
    throughput_edges: tuple[str, ...]
    origins: tuple[Origin, ...]
    vehicle_type: str = "mix"
    #: The origin whose volumes ``onramp_scale`` scales, and the route whose share of its
    #: origin ``offramp_share`` sets (None: the scenario has none).
    onramp_origin: str | None = None
    offramp_route: str | None = None
    #: The vehicle types that count as heavy (``heavy_share``).
    heavy_types: tuple[str, ...] = ()
    #: Set by :func:`dvs_rg.scenario.variant.scenario_variant`: the heavy types' total
    #: probability (None: as in the vtypes file) and the driver-model variant.
    heavy_share: float | None = None
    driver: str = "paper"
    road_speed_limit: float = 33.33
    files: dict[str, str] = field(
        default_factory=lambda: {
            "nodes": "merge.nod.xml",
            "edges": "merge.edg.xml",
            "connections": "merge.con.xml",
            "types": "merge.typ.xml",
            "vtypes": "merge.vtypes.xml",
        }
    )
    #: A road with its own route file (``files["routes"]``, no origins): its last departure
    #: (s), read from the file (not in the repr, which the file's name already keys).
    routes_end: float | None = field(default=None, repr=False)
    #: The road's own episode settings (a road file's ``simulation``: window, warm-up, control
    #: interval), which a ``SimConfig`` takes where it leaves the package's defaults.
    simulation: tuple[tuple[str, int], ...] = field(default=(), repr=False)

    @property
    def own_routes(self) -> bool:
        """Whether the road brings its own route file instead of origins to draw from."""
        return "routes" in self.files

    @property
    def hours(self) -> int:
        if self.own_routes:
            return max(1, -(-int(self.routes_end or 0) // 3600))
        return len(self.origins[0].hourly_volumes)

    @property
    def demand_end(self) -> float:
        """When the demand ends (s): its first origin's hours or grid, or the route file's last departure."""
        if self.own_routes:
            return float(self.routes_end or 0.0)
        first = self.origins[0]
        return 3600 * self.hours if first.grid_volumes is None else first.grid_step * len(first.grid_volumes)

    def source(self, kind: str) -> Path:
        return self.source_dir / self.files[kind]
