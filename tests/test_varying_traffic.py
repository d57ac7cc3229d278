"""Traffic that differs from seed to seed: a demand level drawn per seed, and incidents that
make one lane crawl for a while; both drawn from the demand seed alone."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dvs_rg.core.errors import ConfigError
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.session import SumoSession

LANEDROP = SimConfig(scenario="lanedrop", driver="eidm", window_begin=3000, window_end=3300)


def _episode(sim: SimConfig, seed: int) -> dict:
    session = SumoSession(sim)
    try:
        session.reset(seed)
        limits = np.full(len(session.controlled_lanes), sim.v_max)
        done = False
        speeds = []
        while not done:
            result = session.advance(limits)
            speeds.append(result.readings.speed)
            done = result.done
        return {**session.metrics.as_dict(), "speeds": np.array(speeds)}
    finally:
        session.close()


def test_an_incident_slows_the_system_and_repeats_exactly():
    sim = replace(LANEDROP, incident_probability=1.0, incident_duration=[240, 240], incident_speed=1.0)
    incident = sim.incident(20001)
    assert incident is not None and incident.end - incident.start == 240
    assert sim.window_begin <= incident.start <= sim.window_end - 240
    calm, hit = _episode(LANEDROP, 20001), _episode(sim, 20001)
    assert hit["tts_system"] > calm["tts_system"]
    again = _episode(sim, 20001)
    assert again["tts_system"] == hit["tts_system"]
    np.testing.assert_array_equal(again["speeds"], hit["speeds"])


def test_incidents_and_levels_are_drawn_from_the_seed_alone():
    sim = replace(LANEDROP, incident_probability=0.5, incident_duration=[60, 120], demand_scale_range=[0.8, 1.15])
    seeds = range(20001, 20101)
    incidents = [sim.incident(s) for s in seeds]
    assert 30 < sum(i is not None for i in incidents) < 70
    assert incidents == [sim.incident(s) for s in seeds]
    levels = [sim.demand_level(s) for s in seeds]
    assert min(levels) >= 0.8 and max(levels) <= 1.15 and max(levels) - min(levels) > 0.25
    assert replace(LANEDROP).incident(20001) is None and LANEDROP.demand_level(20001) == 1.0


def test_a_seed_at_its_level_is_the_episode_of_that_fixed_scale():
    varying = replace(LANEDROP, demand_scale_range=[0.8, 1.15])
    level = varying.demand_level(20003)
    fixed = replace(LANEDROP, demand_scale=level)
    assert varying.spec(20003) == fixed.spec()
    assert _episode(varying, 20003)["tts_system"] == _episode(fixed, 20003)["tts_system"]


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"demand_scale_range": [1.2, 0.8]}, "demand_scale_range"),
        ({"incident_probability": 1.5}, "incident_probability"),
        ({"incident_duration": [0, 60]}, "incident_duration"),
        ({"incident_edge": "nowhere"}, "incident_edge"),
    ],
)
def test_bad_values_are_named(values, match):
    with pytest.raises(ConfigError, match=match):
        replace(LANEDROP, **values)
