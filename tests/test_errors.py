"""Bad input gets a clear error naming the value and what is allowed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import dvs_rg
from dvs_rg.core import binaries
from dvs_rg.core.errors import ConfigError, SumoNotFoundError
from dvs_rg.envs.episodes import DemandSchedule, clip_limits
from dvs_rg.scenario.road import get_scenario
from dvs_rg.sim.config import SimConfig, sim_config


@pytest.mark.parametrize(
    ("values", "message"),
    [
        (
            {"scenario": "ring"},
            r"scenario='ring' is not allowed: a shipped road \['lanedrop', 'merge'\]",
        ),
        ({"bogus": 1}, r"unknown simulation parameter 'bogus': allowed keys are \[.*'v_min'"),
        ({"v_min": 31.0}, r"v_min=31.0 is not allowed: a speed below v_max=30.76"),
        ({"v_min": 20.0, "v_max": 20.0}, r"v_min=20.0 is not allowed"),
        ({"control_interval": 7}, r"control_interval=7 is not allowed: a divisor of the window length 2400"),
        ({"control_interval": 0}, r"control_interval=0 is not allowed"),
        ({"window_end": 2000}, r"window_end=2000 is not allowed: a time after window_begin=3000"),
        ({"warmup_begin": 2990}, r"warmup_begin=2990 is not allowed: a time in \[0, window_begin - control"),
        ({"v_max": float("inf")}, r"v_max=inf is not allowed: a finite number"),
        ({"v_min": "fast"}, r"v_min='fast' is not allowed: a value of type float"),
        ({"reward_form": "sparse"}, r"reward_form='sparse' is not allowed: one of \('gated', 'dense'\)"),
    ],
)
def test_bad_config_values_are_named(values, message):
    with pytest.raises(ConfigError, match=message):
        sim_config(**values)


def test_unknown_scenario_and_gym_override():
    with pytest.raises(ConfigError, match=r"scenario=.ring. is not allowed: a shipped road \[.lanedrop., .merge.\] or the path of a road file"):
        get_scenario("ring")
    with pytest.raises(ConfigError, match="unknown simulation parameter 'vmin'"):
        gym.make(dvs_rg.ENV_ID, vmin=10.0)


def test_actions_are_checked_and_clipped():
    clipped, count = clip_limits(np.array([5.0, 40.0, 20.0, 12.88, 30.76]), 12.88, 30.76, 5)
    assert clipped.tolist() == [12.88, 30.76, 20.0, 12.88, 30.76] and count == 2
    with pytest.raises(ConfigError, match=r"action=\[inf"):
        clip_limits(np.array([np.inf, 20, 20, 20, 20]), 12.88, 30.76, 5)
    with pytest.raises(ConfigError, match="expected 5, one per controlled lane"):
        clip_limits(np.array([20.0, 20.0]), 12.88, 30.76, 5)


def test_demand_schedule_checks_and_reproduces():
    with pytest.raises(ConfigError, match="demand_pool=0"):
        DemandSchedule(pool=0)
    with pytest.raises(ConfigError, match="demand_seeds"):
        DemandSchedule(seeds=[])
    a, b = DemandSchedule(base=1), DemandSchedule(base=1)
    seeds = [a.next_seed() for _ in range(4)]
    assert seeds == [b.next_seed() for _ in range(4)] and len(set(seeds)) == 4
    assert DemandSchedule(base=2).next_seed() != seeds[0]
    fixed = DemandSchedule(seeds=[7, 8])
    assert [fixed.next_seed() for _ in range(3)] == [7, 8, 7]


def test_missing_sumo_binary_names_the_package(monkeypatch):
    import sumo

    monkeypatch.setattr(sumo, "SUMO_HOME", "/nonexistent")
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(SumoNotFoundError, match="install the eclipse-sumo package"):
        binaries.sumo_binary("netconvert")


def test_defaults_are_valid():
    config = SimConfig()
    assert config.steps_per_episode == 80


def test_an_unknown_simulation_key_is_a_config_error_naming_it():
    with pytest.raises(
        ConfigError, match=r"unknown simulation parameter 'vmax': allowed keys are \[.*'v_max'"
    ):
        SimConfig(vmax=30)
