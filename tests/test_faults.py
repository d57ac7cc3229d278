"""Sensor-fault and sanitiser transforms on hand-made readings."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.faults import LaneSensorFaults, SanitizeReadings


def _td(occ, spd):
    return TensorDict({"lane_occupancy": torch.tensor(occ), "lane_speed": torch.tensor(spd)}, [])


def test_rate_zero_changes_nothing_and_rate_one_hits_every_lane():
    td = _td([0.1, 0.2, 0.3], [20.0, 25.0, 30.0])
    out = LaneSensorFaults("nan", 0.0)._call(td.clone())
    assert torch.equal(out["lane_speed"], td["lane_speed"])
    out = LaneSensorFaults("nan", 1.0)._call(td.clone())
    assert torch.isnan(out["lane_speed"]).all() and torch.isnan(out["lane_occupancy"]).all()


def test_dropout_reads_zero_on_the_chosen_lanes_only():
    out = LaneSensorFaults("dropout", 1.0, lanes=[1])._call(_td([0.1, 0.2, 0.3], [20.0, 25.0, 30.0]))
    assert out["lane_occupancy"].tolist() == pytest.approx([0.1, 0.0, 0.3])
    assert out["lane_speed"].tolist() == [20.0, 0.0, 30.0]


def test_a_frozen_lane_keeps_its_value_for_the_episode():
    faults = LaneSensorFaults("freeze", 1.0, lanes=[0])
    faults._reset(None, _td([0.1, 0.2], [20.0, 25.0]))
    out = faults._call(_td([0.5, 0.6], [10.0, 11.0]))
    assert out["lane_occupancy"].tolist() == pytest.approx([0.1, 0.6])
    assert out["lane_speed"].tolist() == [20.0, 11.0]
    faults._reset(None, _td([0.9, 0.9], [5.0, 5.0]))  # a new episode: unfrozen, then freezes anew
    assert faults._call(_td([0.3, 0.3], [7.0, 7.0]))["lane_speed"].tolist() == [5.0, 7.0]


def test_noise_is_reproducible_nonnegative_and_on_average_unbiased():
    readings = _td([0.2] * 2000, [20.0] * 2000)
    a = LaneSensorFaults("noise", 1.0, noise_std=0.2, seed=3)._call(readings.clone())["lane_speed"]
    b = LaneSensorFaults("noise", 1.0, noise_std=0.2, seed=3)._call(readings.clone())["lane_speed"]
    assert torch.equal(a, b) and (a >= 0).all()
    assert a.mean().item() == pytest.approx(20.0, rel=0.02) and a.std().item() == pytest.approx(4.0, rel=0.1)


def test_partial_rate_hits_about_that_share():
    out = LaneSensorFaults("nan", 0.3, seed=1)._call(_td([0.2] * 10_000, [20.0] * 10_000))
    assert torch.isnan(out["lane_speed"]).float().mean().item() == pytest.approx(0.3, abs=0.02)


def test_sanitiser_holds_the_last_valid_reading_and_clips():
    clean = SanitizeReadings(free_speed=33.33, speed_cap=66.66)
    first = clean._reset(None, _td([float("nan"), 0.2], [float("nan"), 25.0]))
    assert first["lane_occupancy"].tolist() == pytest.approx([0.0, 0.2])  # free flow stands in
    assert first["lane_speed"].tolist() == pytest.approx([33.33, 25.0])
    out = clean._call(_td([0.4, float("inf")], [float("-inf"), 1e9]))
    assert out["lane_occupancy"].tolist() == pytest.approx([0.4, 0.2])
    assert out["lane_speed"].tolist() == pytest.approx([33.33, 66.66])
    out = clean._call(_td([-1.0, 3.0], [-5.0, 20.0]))
    assert out["lane_occupancy"].tolist() == [0.0, 1.0] and out["lane_speed"].tolist() == [0.0, 20.0]


def test_bad_fault_parameters_are_named():
    with pytest.raises(ConfigError, match="faults.kind='stuck'"):
        LaneSensorFaults("stuck", 0.1)
    with pytest.raises(ConfigError, match="faults.rate=1.5"):
        LaneSensorFaults("nan", 1.5)


def test_a_policy_under_nan_and_extreme_readings_emits_finite_in_range_limits():
    from dvs_rg.algorithms.ppo import build_actor_critic
    from dvs_rg.config.schemas import ModelConfig
    from dvs_rg.envs.merge_env import lane_adjacency, make_env, with_faults
    from tests.conftest import SHORT

    env = with_faults(make_env(SHORT, seed=2), LaneSensorFaults("nan", 0.5, seed=2))
    try:
        for state in ("graph", "flat"):
            actor, _ = build_actor_critic(ModelConfig(state=state), env, lane_adjacency(SHORT))
            with torch.no_grad():
                td = env.rollout(10, policy=actor)
            actions = td["action"]
            assert torch.isfinite(actions).all()
            assert ((actions >= 12.88) & (actions <= 30.76)).all()
            assert td["next", "metrics", "clipped_actions"][-1].item() == 0
            # extreme finite inputs saturate the squashing, never leave the range
            extreme = td[:1].clone()
            extreme["lane_nodes"] = torch.full_like(extreme["lane_nodes"], 1e6)
            extreme["observation"] = torch.full_like(extreme["observation"], -1e6)
            limits = actor(extreme)["action"]
            assert torch.isfinite(limits).all() and ((limits >= 12.88) & (limits <= 30.76)).all()
    finally:
        env.close()
