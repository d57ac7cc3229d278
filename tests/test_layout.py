"""Areas and the lane graph E (paper Eq. 17), derived from the built network."""

from __future__ import annotations

import numpy as np
import pytest

from dvs_rg.scenario.layout import read_layout
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")


@pytest.fixture(scope="module")
def layout(net_file):
    return read_layout(MERGE, net_file)


def test_areas_hold_the_scenarios_lanes(layout):
    sizes = {area: len(idx) for area, idx in layout.areas.items()}
    assert sizes == {"MI": 5, "DSA": 5, "AA": 5, "RI": 1, "MA": 6}
    assert layout.num_lanes == 22
    assert layout.controlled_lanes == tuple(f"m5_{i}" for i in range(5))
    assert [layout.lane_ids[i] for i in layout.merge_indices] == [f"m7_{i}" for i in range(6)]
    assert set(layout.exit_edges) == {"m9", "rout2"}


def test_adjacency_matches_the_listed_connections(layout):
    idx = {lane: i for i, lane in enumerate(layout.lane_ids)}
    expected = np.zeros((22, 22), dtype=np.float32)
    # upstream -> downstream, from docs/SCENARIO.md: i -> i on m4-m5-m6, m6 i -> m7 i+1, rin3 -> m7 0
    for i in range(5):
        expected[idx[f"m4_{i}"], idx[f"m5_{i}"]] = 1
        expected[idx[f"m5_{i}"], idx[f"m6_{i}"]] = 1
        expected[idx[f"m6_{i}"], idx[f"m7_{i + 1}"]] = 1
    expected[idx["rin3_0"], idx["m7_0"]] = 1
    # lateral neighbours on one edge, both ways
    for edge, lanes in [("m4", 5), ("m5", 5), ("m6", 5), ("m7", 6)]:
        for i in range(lanes - 1):
            expected[idx[f"{edge}_{i}"], idx[f"{edge}_{i + 1}"]] = 1
            expected[idx[f"{edge}_{i + 1}"], idx[f"{edge}_{i}"]] = 1
    e = layout.adjacency()
    np.testing.assert_array_equal(e, expected)
    assert np.all(np.diag(e) == 0)
    # the ramp lane has no lateral neighbour and feeds only the acceleration lane
    assert e[idx["rin3_0"]].sum() == 1 and e[:, idx["rin3_0"]].sum() == 0
