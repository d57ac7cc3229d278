"""The state-dependence study finds a planted answer: two conditions whose best constant
plans sit far apart (one at a corner, one inside the box, both far from no control), so
that the oracle beats the one constant plan by a margin the study must measure."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from benchmarks.state_dependent import condition_of, markdown, split_seeds, study
from dvs_rg.core.errors import ConfigError
from dvs_rg.sim.config import SimConfig

LOW, HIGH = 12.88, 30.76
OPTIMA = {"calm": np.array([HIGH, HIGH, LOW, HIGH]), "incident": np.array([18.0, 24.0, 16.0, 27.0])}


def planted(seed: int) -> str:
    return "incident" if seed % 3 == 0 else "calm"


def runner(plan, seeds):
    """tts_system: the seed's own level (cancels in pairing) plus a bowl around its
    condition's optimum; no control (every lane at v_max) costs 20 % more than the optimum."""
    rows = []
    for s in seeds:
        x = np.full(4, HIGH) if plan is None else np.asarray(plan)
        level = 100.0 + (s % 7)
        gap = float(np.sum(((x - OPTIMA[planted(s)]) / (HIGH - LOW)) ** 2))
        rows.append({"tts_system": level * (1 + gap / 2), "trips": 1000.0 - gap})
    return rows


def test_the_oracle_finds_each_conditions_plan_and_measures_its_gap():
    pool, test_seeds = tuple(range(10001, 10061)), tuple(range(20001, 20025))
    record = study(runner, planted, low=LOW, high=HIGH, lanes=4, per_condition=6, sobol=8, cmaes=48,
                   pool=pool, test_seeds=test_seeds)  # fmt: skip
    calm, incident = (np.array(record["per_condition"][c]["plan"]) for c in ("calm", "incident"))
    assert np.allclose(calm, OPTIMA["calm"], atol=0.3)  # a corner: the corner stage finds it exactly
    assert np.abs(incident - OPTIMA["incident"]).max() < 1.5  # inside, far from the start
    constant = np.array(record["constant"]["plan"])
    assert np.abs(constant - OPTIMA["calm"]).max() > 1.0 and np.abs(constant - OPTIMA["incident"]).max() > 1.0
    gap = record["oracle_minus_constant"]
    assert gap["tts_system_hi"] < 0 and gap["seeds"] == 24
    by_method = {e["method"]: e for e in record["paired"]}
    assert by_method["oracle"]["tts_system_diff"] < by_method["constant"]["tts_system_diff"] < 0
    assert set(record["by_condition"]) == {"calm", "incident"}
    text = markdown("planted", record)
    assert "Oracle − constant" in text
    # each condition's change sits inside its own CI, both in percent of No-VSL's mean there
    for line in text.split("By condition")[1].splitlines()[4:]:
        for cell in line.strip("|").split("|")[2:]:
            change, lo, hi = (float(v) for v in re.findall(r"[-+]\d+\.\d+", cell))
            assert lo <= change <= hi, line


def test_conditions_come_from_the_seed_alone():
    incident = replace(SimConfig(scenario="lanedrop"), incident_probability=0.5)
    got = [condition_of(incident, s) for s in range(20001, 20101)]
    assert set(got) == {"incident", "calm"} and got == [condition_of(incident, s) for s in range(20001, 20101)]
    assert all((incident.incident(s) is not None) == (c == "incident") for s, c in zip(range(20001, 20101), got, strict=True))
    levels = replace(SimConfig(scenario="lanedrop"), demand_scale_range=[0.7, 1.3])
    for s in range(20001, 20031):
        level = levels.demand_level(s)
        want = "low" if level < 0.9 else "mid" if level < 1.1 else "high"
        assert condition_of(levels, s) == want
    with pytest.raises(ConfigError, match="no varying traffic"):
        condition_of(SimConfig(), 20001)
    with pytest.raises(ConfigError, match="--per-condition 50"):
        split_seeds(planted, tuple(range(10001, 10031)), 50)


def test_the_study_runs_on_sumo_and_writes_its_tables(tmp_path):
    from benchmarks.state_dependent import main

    short = ["--set", "window_end=3600", "--set", "incident_duration=[120,240]", "--set", "incident_probability=0.5"]
    main(["lanedrop_eidm", *short, "--per-condition", "1", "--sobol", "0", "--cmaes", "1", "--corners", "0",
          "--test-seeds", "20001", "20002", "20003", "--jobs", "2", "--cache", str(tmp_path / "cache"),
          "--out", str(tmp_path / "out")])  # fmt: skip
    import json

    folder = next((tmp_path / "out").iterdir())
    record = json.loads((folder / "summary.json").read_text())
    assert {e["method"] for e in record["paired"]} == {"constant", "oracle", "mtfc_lanes"}
    assert record["constant"]["evaluations"] == 1 and len(record["rows"]) == 12
    assert (folder / "summary.md").read_text().startswith("# Does the best plan depend")
    computed = record["episodes_computed"]
    main(["lanedrop_eidm", *short, "--per-condition", "1", "--sobol", "0", "--cmaes", "1", "--corners", "0",
          "--test-seeds", "20001", "20002", "20003", "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out")])  # fmt: skip
    again = json.loads((folder / "summary.json").read_text())
    assert computed > 0 and again["episodes_computed"] == 0  # a rerun reads every episode back
    assert again["paired"] == record["paired"]


def test_on_a_preset_with_one_schedule_the_study_is_the_peak_study_without_its_oracle(tmp_path):
    """``lanedrop_eidm`` (no seeded traffic) gets the constant plan, the clock and the switch,
    on the first --validation seeds, with the figure of one test seed's limits."""
    import json

    from benchmarks.common import headroom_plan
    from benchmarks.state_dependent import main

    main(["lanedrop_eidm", "--set", "window_end=3600", "--validation", "1", "--sobol", "0", "--cmaes", "1",
          "--constant", "headroom", "--test-seeds", "20001", "20002", "--jobs", "2",
          "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out")])  # fmt: skip
    folder = next((tmp_path / "out").iterdir())
    record = json.loads((folder / "summary.json").read_text())
    assert list(record["fitted"]) == ["constant", "clock", "switch"] and record["validation_seeds"] == [10001]
    constant = record["fitted"]["constant"]  # the headroom study's whole-box plan, not searched again
    assert constant["plan"] == headroom_plan("lanedrop_eidm") and constant["search"] == {"given": 1}
    assert record["fitted"]["clock"]["search"]["start"] == 5  # the clock starts from it
    assert {e["method"] for e in record["paired"]} == {"constant", "clock", "switch", "mtfc_lanes"}
    assert record["switch_minus_clock"]["seeds"] == 2 and "oracle_minus_constant" not in record
    assert (folder / record["figure"]["file"]).stat().st_size > 10_000
    assert "oracle" not in (folder / "table.md").read_text()


def test_a_given_constant_plan_is_checked_and_a_missing_one_named(tmp_path):
    from benchmarks.peak_study import peak_study
    from benchmarks.state_dependent import main
    from dvs_rg.config.presets import scenario_preset

    fixed = scenario_preset("lanedrop_eidm")[1]
    with pytest.raises(ConfigError, match=r"constant_plan.*4 limits"):
        peak_study(lambda f, seeds: [{"tts_system": 1.0}] * len(seeds), fixed, 4, validation=[1], test_seeds=[2],
                   constant_plan=[20.0, 20.0])  # fmt: skip
    with pytest.raises(SystemExit, match="no whole-box plan for 'lanedrop_eidm_peak'"):
        main(["lanedrop_eidm_peak", "--constant", "headroom", "--cache", str(tmp_path / "cache"), "--out", str(tmp_path)])
