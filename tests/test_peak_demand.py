"""The demand peak: drawn from the seed (onset, duration, level within their ranges), its
profile integrated exactly on the demand grid, the departures drawn per cell, and the
presets without a peak unchanged (their config reprs and demand cache keys)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dvs_rg.config.presets import scenario_preset
from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.demand import expected_departures, sample_departures
from dvs_rg.scenario.peak import Peak, grid_scales
from dvs_rg.sim.config import SimConfig


@pytest.fixture(scope="module")
def sim() -> SimConfig:
    return scenario_preset("lanedrop_eidm_peak")[1]


def test_the_peak_follows_the_seed_within_its_ranges_and_spreads_over_them(sim):
    peaks = [sim.peak(s) for s in range(400)]
    assert sim.peak(7) == sim.peak(7) and sim.peak(7) != sim.peak(8)
    onsets = np.array([p.onset for p in peaks]) - sim.window_begin
    durations = np.array([p.duration for p in peaks])
    levels = np.array([p.level for p in peaks])
    shoulders = np.array([p.shoulder for p in peaks])
    for values, (low, high) in ((onsets, sim.peak_onset), (durations, sim.peak_duration),
                                (levels, sim.peak_level), (shoulders, sim.peak_shoulder)):  # fmt: skip
        assert values.min() >= low and values.max() <= high
        span = high - low
        assert values.min() < low + 0.05 * span and values.max() > high - 0.05 * span  # the whole range is drawn
    # the draws are independent of one another: onset and duration uncorrelated
    assert abs(np.corrcoef(onsets, durations)[0, 1]) < 0.15
    # the seed's own stream: the same peak whatever else the config sets
    assert sim.peak(3) == replace(sim, demand_scale=0.9, time_to_teleport=300).peak(3)


def test_the_profile_is_a_trapezoid_and_its_grid_holds_the_exact_cell_means():
    peak = Peak(shoulder=0.5, level=1.0, onset=1000, duration=600, ramp=200)
    assert peak.scale(0) == 0.5 and peak.scale(900) == pytest.approx(0.75) and peak.scale(1300) == 1.0
    assert peak.scale(1700) == pytest.approx(0.75) and peak.scale(5000) == 0.5
    cells = grid_scales(peak, 300, 3000)
    assert len(cells) == 10
    # the area under the profile: 0.5 over 3000 s, plus 0.5 over the full 600 s and two ramps of 200 s
    assert sum(cells) * 300 == pytest.approx(0.5 * 3000 + 0.5 * 600 + 0.5 * 200, abs=1e-3)
    # cell [900, 1200): ramp 900-1000 (mean 0.875), full 1000-1200
    assert cells[3] == pytest.approx((100 * 0.875 + 200 * 1.0) / 300)


def test_the_departures_integrate_the_drawn_volumes(sim):
    seed = 11
    spec, peak = sim.spec(seed), sim.peak(seed)
    base = 6300.0  # lanedrop's mainline volume in the window's hour (3600-7200 s)
    (origin,) = spec.origins
    assert origin.grid_step == 300 and len(origin.grid_volumes) == spec.hours * 12
    expected = expected_departures(spec, sim.window_begin, sim.window_end)
    times = np.linspace(sim.window_begin, sim.window_end, 600_001)
    assert expected == pytest.approx(base * np.trapezoid(peak.scale(times), times) / 3600, rel=1e-3)
    counts = []
    for s in range(20):  # the departures of one spec over many Poisson draws
        departures = sample_departures(spec, s)
        counts.append(sum(sim.window_begin <= d.time < sim.window_end for d in departures))
        in_peak = sum(peak.onset <= d.time < peak.end for d in departures)
        assert abs(in_peak - base * peak.level * peak.duration / 3600) < 5 * np.sqrt(base * peak.duration / 3600)
    assert abs(np.mean(counts) - expected) < 4 * np.sqrt(expected / 20)


def test_the_presets_without_a_peak_keep_their_reprs_and_demand_keys():
    from dvs_rg.core.files import content_hash
    from dvs_rg.scenario.demand import DEMAND_VERSION

    base = scenario_preset("lanedrop_eidm")[1]
    assert "peak" not in repr(base) and "demand_step" not in repr(base)
    assert "grid" not in repr(base.spec(3).origins)
    spec = base.spec(3)
    key = content_hash([spec.source("vtypes"), repr(spec.origins), "3", DEMAND_VERSION,
                        f"heavy={spec.heavy_share} driver={spec.driver}"])  # fmt: skip
    assert key == "7d8f0983d7afe702"  # the route file cached before the demand grid existed
    assert not base.seeded_demand and scenario_preset("lanedrop_eidm_peak")[1].seeded_demand


@pytest.mark.parametrize(("preset", "seed", "digest"), [("lanedrop_eidm", 3, "0e29fa8af2092e7c"),
                                                       ("paper", 20001, "ec1f30063c9f5124")])  # fmt: skip
def test_the_route_files_without_a_peak_stay_byte_identical(preset, seed, digest, tmp_path):
    import hashlib

    from dvs_rg.scenario.demand import build_demand

    spec = scenario_preset(preset)[1].spec()
    path = build_demand(spec, seed, tmp_path / "routes.rou.xml")  # written afresh, not read from the cache
    assert hashlib.sha256(path.read_bytes()).hexdigest()[:16] == digest  # as before the demand grid


@pytest.mark.parametrize(
    ("values", "named"),
    [
        ({"peak_level": [1.1, 1.0]}, "peak_level"),
        ({"peak_level": [1.0, 1.1], "peak_onset": [0, 6000]}, "peak_onset"),
        ({"peak_level": [1.0, 1.1], "demand_scale_range": [0.7, 1.2]}, "peak_level"),
        ({"peak_shoulder": [0.0, 0.5]}, "peak_shoulder"),
        ({"peak_duration": [0, 10]}, "peak_duration"),
        ({"peak_ramp": -1}, "peak_ramp"),
        ({"demand_step": 0}, "demand_step"),
    ],
)
def test_bad_peak_values_are_named(values, named):
    with pytest.raises(ConfigError, match=named):
        SimConfig(scenario="lanedrop", window_begin=3600, window_end=9600, warmup_begin=3000, **values)


def test_a_peak_episode_runs_in_sumo_on_its_own_route_file(sim, tmp_path):
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.rollout.runner import run_episodes

    short = {"window_end": sim.window_begin + 300, "peak_onset": [0, 0]}
    peaked = replace(sim, **short, peak_shoulder=[1.2, 1.2], peak_level=[1.2, 1.2])
    light = replace(sim, **short, peak_shoulder=[0.3, 0.3], peak_level=[0.3, 0.3])
    rows = {name: run_episodes(None, EnvConfig(sim=s), [5])[0] for name, s in (("heavy", peaked), ("light", light))}
    assert rows["heavy"]["trips"] > 2 * rows["light"]["trips"] > 0
