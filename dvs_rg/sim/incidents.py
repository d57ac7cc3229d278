"""An episode's incident on the road: one lane crawls at a set speed for a while."""

from __future__ import annotations

from dataclasses import dataclass

from dvs_rg.scenario.layout import Layout
from dvs_rg.sim.config import Incident


@dataclass(frozen=True)
class PlacedIncident:
    """An :class:`~dvs_rg.sim.config.Incident` on a lane of the running simulation: the lane,
    its crawl over ``[start, end)`` s and the lane's own limit to restore."""

    lane: str
    start: int
    end: int
    crawl: float
    limit: float

    @staticmethod
    def place(lib, layout: Layout, incident: Incident | None) -> PlacedIncident | None:
        """``incident`` on its edge (default: the first throughput edge), or None."""
        if incident is None:
            return None
        edge = incident.edge or layout.throughput_edges[0]
        lanes = lib.edge.getLaneNumber(edge)
        lane = f"{edge}_{min(lanes - 1, int(incident.lane_share * lanes))}"
        return PlacedIncident(lane, incident.start, incident.end, incident.speed, lib.lane.getMaxSpeed(lane))

    def step(self, lib, t: int) -> None:
        """Start or clear the incident at second ``t`` (the time the next step begins)."""
        if t == self.start:
            lib.lane.setMaxSpeed(self.lane, self.crawl)
        elif t == self.end:
            lib.lane.setMaxSpeed(self.lane, self.limit)
