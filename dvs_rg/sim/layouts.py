"""A scenario's lanes, areas and lane graph, read from its built network once per process
(SUMO is not started): what every module that only needs the layout reads, instead of
building a session."""

from __future__ import annotations

from dvs_rg.scenario.layout import Layout, read_layout
from dvs_rg.scenario.network import build_network
from dvs_rg.sim.config import SimConfig

_LAYOUTS: dict[str, Layout] = {}


def scenario_layout(config: SimConfig) -> Layout:
    """The lanes, areas and graph of ``config``'s network, read once per process (the
    network is built, or taken from the cache; SUMO is not started)."""
    spec = config.spec()
    key = repr(spec)  # a spec holds dicts: not hashable
    if key not in _LAYOUTS:
        _LAYOUTS[key] = read_layout(spec, build_network(spec))
    return _LAYOUTS[key]


def controlled_lanes(config: SimConfig) -> tuple[str, ...]:
    """The lanes that get one limit each under ``config``, in action order."""
    layout = scenario_layout(config)
    return tuple(layout.lanes_in(config.controlled(layout.controlled_area)))
