"""DVS-Rule on hand-made lane readings."""

from __future__ import annotations

import pytest
import torch

from dvs_rg.algorithms.rule import RuleConfig, RuleController, downstream_lanes
from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.layout import read_layout
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")


@pytest.fixture(scope="module")
def layout(net_file):
    return read_layout(MERGE, net_file)


def _readings(layout, occupancy: dict[str, float], speed: float = 20.0):
    occ = torch.zeros(layout.num_lanes)
    for lane, value in occupancy.items():
        occ[layout.lane_ids.index(lane)] = value
    return occ, torch.full((layout.num_lanes,), speed)


def test_each_dsa_lane_watches_its_aa_lane_then_the_ma_lane_it_feeds(layout):
    names = [[layout.lane_ids[j] for j in lanes] for lanes in downstream_lanes(layout, 2)]
    assert names == [[f"m6_{i}", f"m7_{i + 1}"] for i in range(5)]


def test_free_flow_posts_v_max_everywhere(layout):
    rule = RuleController(layout, 12.88, 30.76)
    assert rule.limits(*_readings(layout, {})).tolist() == pytest.approx([30.76] * 5)


def test_a_queue_downstream_of_one_lane_meters_that_lane_only(layout):
    rule = RuleController(layout, 12.88, 30.76)
    # MA lane 3 is fed by AA lane 2, fed by DSA lane 2
    limits = rule.limits(*_readings(layout, {"m7_3": 0.30}))
    assert limits.tolist() == pytest.approx([30.76, 30.76, 17.88, 30.76, 30.76])


def test_near_capacity_harmonises_and_needs_both_occupancy_and_flow(layout):
    rule = RuleController(layout, 12.88, 30.76)
    # AA lane 0 at 15 % occupancy and 20 m/s: q = 0.15 * 20 * 3600 / 6.9 = 1565 veh/h < 1600
    assert rule.limits(*_readings(layout, {"m6_0": 0.15}, speed=20.0))[0].item() == pytest.approx(30.76)
    # at 25 m/s the flow is 1957 veh/h >= 1600: v_mid
    assert rule.limits(*_readings(layout, {"m6_0": 0.15}, speed=25.0))[0].item() == pytest.approx(24.59)


def test_batched_readings_and_the_policy_interface(layout):
    from tensordict import TensorDict

    rule = RuleController(layout, 12.88, 30.76)
    occ, spd = _readings(layout, {"m6_4": 0.5})
    td = TensorDict({"lane_occupancy": occ.expand(3, -1), "lane_speed": spd.expand(3, -1)}, [3])
    assert rule(td)["action"].shape == (3, 5)
    assert td["action"][:, 4].tolist() == pytest.approx([17.88] * 3)


def test_bad_thresholds_are_named():
    with pytest.raises(ConfigError, match="occupancy_mid=0.5"):
        RuleConfig(occupancy_mid=0.5, occupancy_high=0.3)
    with pytest.raises(ConfigError, match="v_low=30.0"):
        RuleConfig(v_low=30.0, v_mid=20.0)
