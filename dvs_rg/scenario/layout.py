"""The lane layout read from a built network: areas → lanes, and the lane graph E.

Nothing here is hand-typed: the lanes of each area, their order, lengths and connections
come from the ``.net.xml``. State order is the areas' order, each edge's lanes by index
(SUMO lane 0 is the rightmost).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dvs_rg.scenario.spec import ScenarioSpec


@dataclass(frozen=True)
class Layout:
    """State lanes, their areas and the adjacency of paper Eq. 17."""

    lane_ids: tuple[str, ...]
    lane_area: tuple[str, ...]
    lane_lengths: tuple[float, ...]
    #: (from_lane, to_lane) connections between state lanes, as in the network.
    connections: tuple[tuple[str, str], ...]
    controlled_area: str
    merge_area: str
    #: Every edge of the network (internal ones excluded) and its lane ids.
    edge_lanes: dict[str, tuple[str, ...]]
    throughput_edges: tuple[str, ...]
    #: Edges where routes end (no outgoing connection).
    exit_edges: tuple[str, ...]
    road_speed_limit: float

    @property
    def num_lanes(self) -> int:
        return len(self.lane_ids)

    def area_indices(self, area: str) -> list[int]:
        """State indices of ``area``'s lanes."""
        return [i for i, a in enumerate(self.lane_area) if a == area]

    @property
    def controlled_lanes(self) -> tuple[str, ...]:
        return self.lanes_in((self.controlled_area,))

    def lanes_in(self, areas) -> tuple[str, ...]:
        """The lane ids of ``areas``, area by area in the given order."""
        return tuple(self.lane_ids[i] for area in areas for i in self.area_indices(area))

    @property
    def merge_indices(self) -> list[int]:
        return self.area_indices(self.merge_area)

    @property
    def areas(self) -> dict[str, list[int]]:
        return {a: self.area_indices(a) for a in dict.fromkeys(self.lane_area)}

    def adjacency(self) -> np.ndarray:
        """E with e_ij = 1 when lane i feeds lane j directly or i, j are lateral neighbours.

        Shape ``[num_lanes, num_lanes]``, float32, zero diagonal (paper Eq. 17: i ≠ j).
        Lateral neighbours are lanes of one edge whose indices differ by one (symmetric);
        connections are directed, upstream → downstream.
        """
        index = {lane: i for i, lane in enumerate(self.lane_ids)}
        e = np.zeros((self.num_lanes, self.num_lanes), dtype=np.float32)
        for src, dst in self.connections:
            e[index[src], index[dst]] = 1.0
        for lanes in self.edge_lanes.values():  # an edge's lanes, by index
            for a, b in zip(lanes[:-1], lanes[1:], strict=True):
                if a in index and b in index:
                    e[index[a], index[b]] = e[index[b], index[a]] = 1.0
        return e


def read_layout(spec: ScenarioSpec, net_file: Path) -> Layout:
    """Read the layout of ``spec``'s areas from the built network ``net_file``."""
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=False)
    lane_ids: list[str] = []
    lane_area: list[str] = []
    lengths: list[float] = []
    for area, edges in spec.areas.items():
        for edge_id in edges:
            if not net.hasEdge(edge_id):
                raise ValueError(f"area {area} names edge {edge_id!r}, absent from {net_file}")
            for lane in net.getEdge(edge_id).getLanes():
                lane_ids.append(lane.getID())
                lane_area.append(area)
                lengths.append(float(lane.getLength()))
    state = set(lane_ids)
    connections = []
    for lane_id in lane_ids:
        for conn in net.getLane(lane_id).getOutgoing():
            target = conn.getToLane().getID()
            if target in state:
                connections.append((lane_id, target))
    edge_lanes = {
        e.getID(): tuple(lane.getID() for lane in e.getLanes()) for e in net.getEdges(withInternal=False)
    }
    exit_edges = tuple(e.getID() for e in net.getEdges(withInternal=False) if not e.getOutgoing())
    return Layout(
        lane_ids=tuple(lane_ids),
        lane_area=tuple(lane_area),
        lane_lengths=tuple(lengths),
        connections=tuple(connections),
        controlled_area=spec.controlled_area,
        merge_area=spec.merge_area,
        edge_lanes=edge_lanes,
        throughput_edges=spec.throughput_edges,
        exit_edges=exit_edges,
        road_speed_limit=spec.road_speed_limit,
    )
