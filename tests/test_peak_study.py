"""The feedback study on a peak preset finds planted answers: a switch threshold far from
where its search starts, a clock window, and the gaps between the fitted controllers."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.peak_study import families, markdown, peak_study
from dvs_rg.algorithms.baselines import ClockPlan, OnsetPlan, PiecewisePlan
from dvs_rg.config.presets import scenario_preset

#: The planted optimum of the switch: on at 0.25 (its search starts at 0.02 and a grid up
#: to 0.15), off at 0.6 × on.
ON, SHARE = 0.25, 0.6
#: The switch's planted on-plan: a corner, far from the constant plan's optimum (20 m/s).
SWITCH_PLAN = [30.76, 12.88, 12.88, 12.88]


@pytest.fixture(scope="module")
def sim():
    return scenario_preset("lanedrop_eidm_peak")[1]


def runner(sim):
    def run(factory, seeds):
        rows = []
        for s in seeds:
            level = 100.0 + 5 * (s % 4)  # the seed's own level: cancels in the pairing
            if factory is None:
                share = 1.0
            elif isinstance(factory, OnsetPlan):
                share = 0.7
            elif isinstance(factory, ClockPlan):  # best on over 20-80 min of the window
                on, off = (factory.on - sim.window_begin) / 60, (factory.off - sim.window_begin) / 60
                share = 0.9 + 1e-4 * ((on - 20) ** 2 + (off - 80) ** 2)
            elif isinstance(factory, PiecewisePlan):
                share = 0.92 + 1e-4 * float(np.sum((np.array(factory.limits[0]) - 20.0) ** 2))
            elif type(factory.config).__name__ == "SwitchConfig":
                c = factory.config
                share = 0.8 + 2 * (c.on - ON) ** 2 + 0.2 * (c.off / c.on - SHARE) ** 2
                share += 1e-4 * float(np.sum((np.array(c.plan) - SWITCH_PLAN) ** 2))
            else:  # MTFC
                share = 0.95
            tts = level * share
            rows.append({"tts_system": tts, "trips": 1000.0, "tst": 3600 * tts, "awt": 10 * share})
        return rows

    return run


def test_the_study_finds_the_planted_threshold_and_the_gaps(sim):
    from dvs_rg.evaluation.methods import mtfc_policy

    record = peak_study(runner(sim), sim, 4, validation=[1, 2, 3, 4], test_seeds=list(range(100, 124)),
                        sobol=16, cmaes=40, refine=True, extra={"mtfc_lanes": mtfc_policy()})  # fmt: skip
    switch = record["fitted"]["switch"]
    assert switch["search"]["start"] == 5 and abs(switch["on"] - ON) < 0.03  # beyond its starts
    assert abs(switch["off"] / switch["on"] - SHARE) < 0.15
    assert switch["plan"] == SWITCH_PLAN and switch["search"]["plan_corner"] == 16  # the second stage's find
    clock = record["fitted"]["clock"]
    assert abs(clock["on_s"] - sim.window_begin - 1200) <= 900 and abs(clock["off_s"] - sim.window_begin - 4800) <= 900
    gaps = {k: record[k]["tts_system_diff_%"] for k in record if k.endswith("_minus_constant")}
    assert set(gaps) == {"clock_minus_constant", "switch_minus_constant", "oracle_minus_constant",
                         "mtfc_lanes_minus_constant"}  # fmt: skip
    assert gaps["oracle_minus_constant"] < gaps["switch_minus_constant"] < gaps["clock_minus_constant"] < 0
    assert gaps["mtfc_lanes_minus_constant"] > 0
    assert record["switch_minus_clock"]["tts_system_hi"] < 0
    assert record["switch_minus_clock"]["tts_system_better"] == 24
    text = markdown("planted", record)
    assert "switch_minus_clock" in text and "on at occupancy" in text


def test_the_fitted_points_build_their_controllers(sim):
    fams = families(sim, 4)
    clock = fams["clock"].build(np.array([20.0] * 4 + [10.0, 50.0]))
    assert (clock.on, clock.off) == (sim.window_begin + 600, sim.window_begin + 3000)
    switch = fams["switch"].build(np.array([20.0] * 4 + [0.1, 0.5]))
    assert (switch.config.on, switch.config.off, switch.config.plan) == (0.1, 0.05, [20.0] * 4)
    oracle = fams["oracle"].build(np.array([20.0] * 4 + [-5.0, 10.0]))
    peak = sim.peak(7)
    assert oracle.window(7) == (peak.onset - peak.ramp - 300, peak.end + peak.ramp + 600)
    assert oracle.window(7) != oracle.window(8)  # each seed its own peak


def test_the_validation_seeds_hold_early_and_late_peaks_in_equal_numbers(sim):
    from benchmarks.peak_study import onset_half
    from benchmarks.state_dependent import POOL, split_seeds
    from dvs_rg.config.seeds import first_validation

    halves = split_seeds(lambda s: onset_half(sim, s), first_validation(POOL), 2)
    middle = sim.window_begin + sum(sim.peak_onset) / 2
    assert [sim.peak(s).onset < middle for s in halves["early"]] == [True, True]
    assert [sim.peak(s).onset >= middle for s in halves["late"]] == [True, True]
    assert all(onset_half(sim, s) == "late" for s in (10001, 10003, 10004))  # the first four: three late


def test_on_a_preset_with_one_schedule_the_study_has_no_oracle_and_finds_the_switch():
    """``lanedrop_eidm`` draws no peak: the oracle has nothing to know, so the study fits the
    constant plan, the clock and the switch, and still finds the planted threshold."""
    from benchmarks.state_dependent import varying

    fixed = scenario_preset("lanedrop_eidm")[1]
    assert not varying(fixed) and fixed.peak(20001) is None
    assert list(families(fixed, 4)) == ["constant", "clock", "switch"]
    record = peak_study(runner(fixed), fixed, 4, validation=[1, 2, 3, 4], test_seeds=list(range(100, 124)),
                        sobol=16, cmaes=40)  # fmt: skip
    assert list(record["fitted"]) == ["constant", "clock", "switch"]
    assert {e["method"] for e in record["paired"]} == {"constant", "clock", "switch"}
    assert not any("oracle" in k for k in record)
    assert abs(record["fitted"]["switch"]["on"] - ON) < 0.03  # beyond its starts (0.02 to 0.15)
    assert record["switch_minus_clock"]["tts_system_hi"] < 0
    assert "oracle" not in markdown("planted", record)
    given = peak_study(runner(fixed), fixed, 4, validation=[1, 2, 3, 4], test_seeds=list(range(100, 124)),
                       sobol=16, cmaes=40, constant_plan=[25.0] * 4)  # fmt: skip
    assert given["fitted"]["constant"]["point"] == [25.0] * 4 and given["fitted"]["constant"]["evaluations"] == 1
    assert abs(given["fitted"]["switch"]["on"] - ON) < 0.03  # found from the given plan too
    assert "(given, not searched)" in markdown("planted", given)
