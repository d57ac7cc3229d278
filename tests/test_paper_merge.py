"""The paper-merge benchmark's tables: the training seeds pooled per test seed, and each alone."""

from __future__ import annotations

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
