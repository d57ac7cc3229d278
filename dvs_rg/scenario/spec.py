"""What a scenario is made of: its XML sources, its areas, its demand.

A :class:`ScenarioSpec` is plain data; everything else (the network file, the route files,
the lane layout) is derived from it. New scenarios are added to :data:`SCENARIOS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dvs_rg.core.errors import ConfigError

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

    @property
    def hours(self) -> int:
        return len(self.origins[0].hourly_volumes)

    def source(self, kind: str) -> Path:
        return self.source_dir / self.files[kind]


MERGE = ScenarioSpec(
    name="merge",
    source_dir=SUMO_SOURCES / "merge",
    areas={"MI": ("m4",), "DSA": ("m5",), "AA": ("m6",), "RI": ("rin3",), "MA": ("m7",)},
    controlled_area="DSA",
    merge_area="MA",
    throughput_edges=("m8", "rout1"),
    origins=(
        Origin(
            name="mainline",
            hourly_volumes=(3999, 7236, 6429, 6702, 6406),
            routes=(
                Route("M2M", ("m2", "m3", "m4", "m5", "m6", "m7", "m8", "m9"), 0.75),
                Route("M2Off", ("m2", "m3", "m4", "m5", "m6", "m7", "rout1", "rout2"), 0.25),
            ),
        ),
        Origin(
            name="onramp",
            hourly_volumes=(480, 1153, 1129, 1176, 1095),
            routes=(Route("On2M", ("rin2", "rin3", "m7", "m8", "m9"), 1.0),),
        ),
    ),
    onramp_origin="onramp",
    offramp_route="M2Off",
    heavy_types=("type1", "type2"),
)

#: A lane-drop bottleneck (after Wu et al. 2020, differential VSL by actor-critic on SUMO):
#: four lanes, the leftmost ending at the end of MA (``sumo/lanedrop/README.md``).
LANEDROP = ScenarioSpec(
    name="lanedrop",
    source_dir=SUMO_SOURCES / "lanedrop",
    areas={"MI": ("m4",), "DSA": ("m5",), "AA": ("m6",), "MA": ("m7",)},
    controlled_area="DSA",
    merge_area="MA",
    throughput_edges=("m8",),
    origins=(
        Origin(
            name="mainline",
            hourly_volumes=(3600, 6300, 5900, 6100, 5800),
            routes=(Route("M2M", ("m2", "m3", "m4", "m5", "m6", "m7", "m8", "m9"), 1.0),),
        ),
    ),
    heavy_types=("type1", "type2"),
    files={
        "nodes": "lanedrop.nod.xml",
        "edges": "lanedrop.edg.xml",
        "connections": "lanedrop.con.xml",
        "types": "lanedrop.typ.xml",
        "vtypes": "../merge/merge.vtypes.xml",
    },
)

SCENARIOS: dict[str, ScenarioSpec] = {"merge": MERGE, "lanedrop": LANEDROP}


def get_scenario(name: str) -> ScenarioSpec:
    """The scenario called ``name``; a clear error lists the known ones."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ConfigError(
            f"scenario={name!r} is not allowed: known scenarios are {sorted(SCENARIOS)}"
        ) from None
