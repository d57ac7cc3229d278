"""The paper-merge benchmark's tables: the training seeds pooled per test seed, and each alone."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.paper_merge import markdown, summarise
from dvs_rg.config.metric_registry import COLUMNS


def _row(method: str, run: str, seed: int, tts: float) -> dict:
    return {"method": method, "run": run, "seed": seed, **{m: 1.0 for m in COLUMNS}, "tts_system": tts}


def test_the_runs_pool_per_test_seed_and_each_is_paired_alone():
    rows = []
    for s in range(20001, 20005):
        rows.append(_row("no_vsl", "no_vsl", s, 100.0 + s % 3))
        rows.append(_row("rg_signal", "rg_signal_seed0", s, 90.0 + s % 3))  # -10 on every seed
        rows.append(_row("rg_signal", "rg_signal_seed1", s, 104.0 + s % 3 + (s % 2)))  # +4 or +5
    summary = summarise(rows)
    pooled = {e["method"]: e for e in summary["pooled"]}["rg_signal"]
    assert pooled["tts_system_diff"] == pytest.approx((-10 + 4.5) / 2)
    per_run = {e["method"]: e for e in summary["per_run"]}
    assert per_run["rg_signal_seed0"]["tts_system_diff"] == pytest.approx(-10.0)
    assert per_run["rg_signal_seed0"]["tts_system_better"] == 4 and per_run["rg_signal_seed1"]["tts_system_better"] == 0
    text = markdown(summary, {"test_seeds": list(range(4)), "seeds": [0, 1], "command": "c", "commit": "abc"})
    assert "## Each training seed" in text and "rg_signal_seed1" in text


def test_the_congested_table_takes_the_whole_box_searchs_plan_once_it_is_there(tmp_path):
    import json

    from benchmarks.congested import CONSTANT_PLAN, fitted_plan

    summary = tmp_path / "summary.json"
    old = {"scenario": "lanedrop_eidm", "kind": "fixed", "objective": "efficiency", "plan": [[30.76] * 4]}
    summary.write_text(json.dumps([old]))
    assert fitted_plan(summary) == list(CONSTANT_PLAN)  # the old search's row: no "search" stages
    new = {**old, "plan": [[30.76, 13.0, 12.88, 14.2]], "search": {"corner": 16, "sobol": 16, "cmaes": 24}}
    summary.write_text(json.dumps([old | {"scenario": "paper"}, new]))
    assert fitted_plan(summary) == [30.76, 13.0, 12.88, 14.2]
    assert fitted_plan(tmp_path / "absent.json") == list(CONSTANT_PLAN)


def test_the_plan_started_runs_are_held_to_issue_35s_targets(tmp_path):
    """rg_congested_plan's targets: the mean over runs against the plan (<= +1 veh·h) and
    each run against lane MTFC, from a planted episodes.csv where seed 2 loses to MTFC."""
    import csv

    from benchmarks.congested import learners, write_targets

    plan = [24.0941, 14.8441, 13.625, 15.7186]
    plan_name = "fixed[24.0941,14.8441,13.625,15.7186]"
    offsets = {"rg_congested_plan_seed0": -0.5, "rg_congested_plan_seed1": +0.5, "rg_congested_plan_seed2": +3.0}
    rows = []
    for s in range(20001, 20009):
        wobble = (s % 3) * 0.1
        rows.append(_row("no_vsl", "no_vsl", s, 130.0 + wobble))
        rows.append(_row("mtfc_lanes", "mtfc_lanes", s, 122.0 + wobble + (s % 2) * 0.2))
        rows.append(_row(plan_name, plan_name, s, 120.0 + wobble))
        for run, offset in offsets.items():
            rows.append(_row("rg_congested_plan", run, s, 120.0 + offset + wobble + (s % 2) * 0.1))
    with (tmp_path / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert learners(["rg_congested_plan"]) == ("rg_congested_plan", "ppo_congested_plan")
    assert learners(["rg_congested", "ppo_congested"]) == ("rg_congested", "ppo_congested")
    targets = write_targets(tmp_path, plan, learners(["rg_congested_plan"]))
    assert targets["rg_minus_constant_plan"]["tts_system_diff"] == pytest.approx(1.0 + 0.05)
    assert targets["DVS-RG − constant plan <= +1 veh·h (mean over training seeds)"] is False
    assert targets["DVS-RG training seeds worse than lane MTFC (mean difference > 0)"] == 1
    assert targets["runs_minus_mtfc"]["rg_congested_plan_seed2"]["tts_system_diff"] > 0
    assert targets["runs_minus_constant_plan"]["rg_congested_plan_seed0"]["tts_system_diff"] == pytest.approx(-0.45)
    over_seeds = targets["rg_minus_constant_plan_over_training_seeds"]  # the runs' means: -0.45, +0.55, +3.05
    assert over_seeds["training_seeds"] == ["0", "1", "2"]
    assert over_seeds["diff"] == pytest.approx(1.05)
    half = 4.302653 * np.std([-0.45, 0.55, 3.05], ddof=1) / np.sqrt(3)
    assert (over_seeds["lo"], over_seeds["hi"]) == pytest.approx((1.05 - half, 1.05 + half), abs=1e-4)
    text = (tmp_path / "targets.md").read_text()
    assert "DVS-RG is rg_congested_plan" in text and "rg_congested_plan_seed2 − lane MTFC" in text
    assert f"DVS-RG − constant plan over training seeds: +1.05 [{1.05 - half:+.2f}, {1.05 + half:+.2f}] (seeds 0,1,2)" in text


def test_the_switching_reference_pairs_only_on_the_same_no_vsl_episodes(tmp_path):
    """The state-dependent study's switch rows join the targets where its No-VSL episodes are
    the evaluation's own (a planted switch 1 veh·h worse than the plan), and are left out,
    with the seeds named, where one No-VSL episode differs."""
    import csv
    import json

    from benchmarks.congested import switch_rows, write_targets

    plan = [24.0941, 14.8441, 13.625, 15.7186]
    rows, study_rows = [], []
    for s in range(20001, 20009):
        wobble = (s % 3) * 0.1
        rows.append(_row("no_vsl", "no_vsl", s, 130.0 + wobble))
        rows.append(_row("mtfc_lanes", "mtfc_lanes", s, 122.0 + wobble))
        rows.append(_row("fixed[24.0941,14.8441,13.625,15.7186]", "fixed", s, 120.0 + wobble))
        for k, offset in enumerate((-0.5, +0.5, +3.0)):
            rows.append(_row("rg_congested_plan", f"rg_congested_plan_seed{k}", s, 120.0 + offset + wobble))
        study_rows += [{**_row("no_vsl", "no_vsl", s, 130.0 + wobble)}, {**_row("switch", "switch", s, 121.0 + wobble)}]
    with (tmp_path / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    study = tmp_path / "summary.json"
    study.write_text(json.dumps({"commit": "abcdef0123", "rows": [{k: v for k, v in r.items() if k != "run"}
                                                                  for r in study_rows]}))  # fmt: skip
    targets = write_targets(tmp_path, plan, ("rg_congested_plan", "ppo_congested_plan"), study)
    assert targets["rg_minus_switch"]["tts_system_diff"] == pytest.approx(0.0)  # runs' mean +1 on the plan
    assert targets["runs_minus_switch"]["rg_congested_plan_seed0"]["tts_system_diff"] == pytest.approx(-1.5)
    assert targets["rg_minus_switch_over_training_seeds"]["diff"] == pytest.approx(0.0)
    assert targets["DVS-RG − switch CI below 0 (stretch)"] is False
    text = (tmp_path / "targets.md").read_text()
    assert "rg_congested_plan_seed2 − switch per test seed: tts_system +2.00" in text
    assert "| switch | -9.00 [-9.00, -9.00]" in text  # the study's switch against the same No-VSL

    study_rows[4]["tts_system"] += 0.5  # seed 20003's No-VSL episode is not this evaluation's
    study.write_text(json.dumps({"rows": study_rows}))
    switch, note = switch_rows(rows, study)
    assert switch == [] and "differ" in note and "[20003]" in note
    targets = write_targets(tmp_path, plan, ("rg_congested_plan", "ppo_congested_plan"), study)
    assert targets["rg_minus_switch"] is None and "DVS-RG − switch CI below 0 (stretch)" not in targets
    assert "not paired" in (tmp_path / "targets.md").read_text()
    assert switch_rows(rows, tmp_path / "absent.json")[0] == []
