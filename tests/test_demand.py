"""Demand: Poisson hourly volumes, route shares, departure times, reproducibility."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import Counter

import pytest

from dvs_rg.scenario.demand import build_demand, sample_departures
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hourly_counts_are_within_poisson_bounds(seed):
    departures = sample_departures(MERGE, seed)
    counts = Counter((d.origin, int(d.time // 3600)) for d in departures)
    for origin in MERGE.origins:
        for hour, mean in enumerate(origin.hourly_volumes):
            # 5 standard deviations: a false alarm once in ~3.5 million draws
            assert abs(counts[(origin.name, hour)] - mean) <= 5 * math.sqrt(mean), (origin.name, hour)


def test_route_shares_and_times():
    departures = sample_departures(MERGE, 7)
    mainline = [d for d in departures if d.origin == "mainline"]
    share = sum(d.route == "M2M" for d in mainline) / len(mainline)
    sd = math.sqrt(0.75 * 0.25 / len(mainline))
    assert abs(share - 0.75) <= 5 * sd
    assert {d.route for d in departures if d.origin == "onramp"} == {"On2M"}
    times = [d.time for d in departures]
    assert times == sorted(times)
    assert times[0] >= 0.0 and times[-1] < MERGE.hours * 3600


def test_same_seed_same_demand_other_seed_other_demand():
    assert sample_departures(MERGE, 5) == sample_departures(MERGE, 5)
    assert sample_departures(MERGE, 5) != sample_departures(MERGE, 6)


def test_route_file_holds_the_four_vehicle_types(tmp_path):
    path = build_demand(MERGE, 0, tmp_path / "merge.rou.xml")
    root = ET.parse(path).getroot()
    vtypes = {v.get("id"): v for v in root.iter("vType")}
    assert sorted(vtypes) == ["type1", "type2", "type3", "type4"]
    assert [float(vtypes[t].get("probability")) for t in sorted(vtypes)] == [0.1, 0.1, 0.4, 0.4]
    assert [vtypes[t].get("carFollowModel") for t in sorted(vtypes)] == ["Krauss", "IDM", "Krauss", "IDM"]
    assert [float(vtypes[t].get("length")) for t in sorted(vtypes)] == [8.0, 8.0, 3.5, 3.5]
    assert [float(vtypes[t].get("lcSpeedGain")) for t in sorted(vtypes)] == [1.0, 0.8, 1.0, 0.8]
    vehicles = root.findall("vehicle")
    assert len(vehicles) == len(sample_departures(MERGE, 0))
    assert {v.get("departLane") for v in vehicles} == {"random"}
