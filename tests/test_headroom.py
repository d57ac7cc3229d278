"""The headroom instrument: plans, paired statistics, presets, and a resumable study on a
short window."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from dvs_rg.algorithms.baselines import PiecewisePlan
from dvs_rg.config.presets import scenario_preset
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.studies.headroom import Study, objective_value, paired_change
from dvs_rg.studies.headroom_cli import Budget, corner_groups
from dvs_rg.studies.headroom_summary import meets_bar, write_summary


def test_piecewise_plan_splits_the_window_into_equal_segments():
    plan = PiecewisePlan(((30.0,), (20.0,), (15.0,)), begin=3000, end=3090)
    assert [plan.segment(t) for t in (3000, 3029, 3030, 3060, 3089, 3090)] == [0, 0, 1, 2, 2, 2]


def test_paired_change_is_the_mean_difference_in_percent_of_the_base_with_a_t_interval():
    base = [{"m": 100.0}, {"m": 200.0}, {"m": 300.0}]
    rows = [{"m": 99.0}, {"m": 198.0}, {"m": 297.0}]  # differences -1, -2, -3: mean -2, std 1
    mean, lo, hi = paired_change(rows, base, "m")
    half = 4.302653 / math.sqrt(3)
    assert mean == pytest.approx(-1.0)  # -2 of a base mean of 200
    assert (lo, hi) == (pytest.approx(100 * (-2 - half) / 200), pytest.approx(100 * (-2 + half) / 200))


def test_objectives_score_relative_changes_and_penalise_a_slower_system_in_safety():
    base = [{"tts_system": 100.0, "npc": 1000.0}]
    better_flow = [{"tts_system": 90.0, "npc": 1000.0}]
    safer_but_slower = [{"tts_system": 110.0, "npc": 800.0}]
    assert objective_value(better_flow, base, "efficiency") == pytest.approx(-0.1)
    assert objective_value(safer_but_slower, base, "safety") == pytest.approx(-0.2 + 4 * 0.1)


def test_the_bar_needs_a_ci_that_excludes_zero():
    row = {"kind": "fixed", "tts_system_change_pct": -6.0, "ci_low_pct": -9.0, "ci_high_pct": -3.0,
           "npc_change_pct": 0.0, "npc_ci_low_pct": -1.0, "npc_ci_high_pct": 1.0}  # fmt: skip
    assert meets_bar(row) == "efficiency"
    assert meets_bar({**row, "ci_high_pct": 0.5}) is None
    safety = {**row, "tts_system_change_pct": 0.5, "ci_low_pct": -1.0, "ci_high_pct": 2.0,
              "npc_change_pct": -12.0, "npc_ci_low_pct": -15.0, "npc_ci_high_pct": -9.0}  # fmt: skip
    assert meets_bar(safety) == "safety"
    assert meets_bar({**safety, "ci_low_pct": 0.2}) is None  # TTS significantly worse
    assert meets_bar({**row, "kind": "per_seed"}) is None  # a bound, not a controller


def test_presets_and_overrides_are_validated():
    label, sim, values = scenario_preset("lanedrop", ["demand_scale=1.1"])
    assert label == "lanedrop@demand_scale=1.1" and sim.scenario == "lanedrop" and sim.demand_scale == 1.1
    with pytest.raises(ConfigError, match="known presets are"):
        scenario_preset("ring")
    with pytest.raises(ConfigError, match="vmax=30"):
        scenario_preset("paper", ["vmax=30"])
    with pytest.raises(ConfigError, match="demand_scale"):
        scenario_preset("paper", ["demand_scale=-1"])
    with pytest.raises(ConfigError, match="--segments"):
        Budget(segments=0)
    with pytest.raises(ConfigError, match="--corners"):
        Budget(corners=2)
    drop = ("m5_0", "m5_1", "m5_2", "m5_3")
    assert Budget().open_loop("fixed", drop) == 16 + 16 + 24  # every corner of the lane drop first
    wide = tuple(f"m{e}_{k}" for e in (4, 5, 6) for k in range(5))  # merge_eidm_wide: MI, DSA, AA
    assert corner_groups(wide) == [[0, 5, 10], [1, 6, 11], [2, 7, 12], [3, 8, 13], [4, 9, 14]]
    assert Budget().open_loop("fixed", wide) == 32 + 16 + 24  # not 2^15 corners
    assert corner_groups(drop) == [[0], [1], [2], [3]]


def test_a_short_study_writes_its_rows_and_resumes_without_rerunning(tmp_path, short_config):
    budget = Budget(fixed=2, fixed_sobol=1, piecewise=2, piecewise_sobol=1, corners=0, feedback=1,
                    per_seed_seeds=1, per_seed_evals=2, segments=2)  # fmt: skip

    def study():
        return Study("short", EnvConfig(sim=short_config), {"window_end": 3120}, tmp_path, budget,
                     val_seeds=[10001], test_seeds=[20001, 20002], objectives=("efficiency",),
                     jobs=1, progress=False)  # fmt: skip

    first = study()
    rows = first.run()
    kinds = [r["kind"] for r in rows]
    assert kinds == ["fixed", "piecewise", "feedback", "feedback", "feedback", "feedback", "per_seed"]
    assert [r.get("method") for r in rows if r["kind"] == "feedback"] == [
        "rule",
        "mtfc_uniform",
        "mtfc_lanes",
        "switch",
    ]
    switch = next(r for r in rows if r.get("method") == "switch")  # tuned like MTFC: thresholds and plan
    assert set(switch["gains"]) == {"on", "off", "plan"} and len(switch["gains"]["plan"]) == 5
    fixed = rows[0]
    assert len(fixed["plan"]) == 1 and len(fixed["plan"][0]) == 5 and fixed["evaluations"] == 3
    assert fixed["search"] == {"sobol": 1, "cmaes": 2}
    assert all(math.isfinite(r["tts_system_change_pct"]) for r in rows)
    assert rows[-1]["ci_low_pct"] is None  # one seed: no interval, written as null (valid JSON)
    assert first.episodes.computed > 0
    # the per-seed best also weighs every controller the study scored (their runs are
    # open-loop sequences too), each rebuilt from its row
    assert rows[-1]["candidates"] == 1 + 6
    from dvs_rg.rollout.episode_cache import describe

    assert [describe(first.factory_of(r)) for r in rows[:-1]] == [r["controller"] for r in rows[:-1]]
    again = study()
    drop = [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in again.run()] == drop
    assert again.episodes.computed == 0  # every episode and every trial came from disk
    stored = json.loads((tmp_path / "short" / "rows.json").read_text())
    assert all(r["wall_s"] >= first_r["wall_s"] for r, first_r in zip(stored, rows, strict=True))  # summed
    summary = write_summary(tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text()) == summary and len(summary) == len(rows)
    text = (tmp_path / "summary.md").read_text()
    assert "| short | fixed |" in text and "No-VSL on the test seeds" in text
    baseline = json.loads((tmp_path / "short" / "baseline.json").read_text())
    assert baseline["seeds"] == 2 and baseline["tst_paper"] <= baseline["tst"]
    # a later part replaces its own rows and keeps the others
    Study("short", EnvConfig(sim=short_config), {}, tmp_path, budget, val_seeds=[10001],
          test_seeds=[20001, 20002], objectives=("efficiency",), kinds=("fixed",), jobs=1,
          progress=False).run()  # fmt: skip
    assert len(json.loads((tmp_path / "short" / "rows.json").read_text())) == len(rows)
    assert (tmp_path / "headroom.png").stat().st_size > 0


#: What each committed headroom cache holds on the 24 test seeds, beside No-VSL: DVS-Rule is
#: keyed by a module path (``dvs_rg.evaluate.rule_policy``, its ``cache_name``), which must
#: survive the code moving, and lane MTFC by its class and settings.
COMMITTED_CACHES = {
    "lanedrop": ("rule", "mtfc_lanes"), "lanedrop_eidm": ("rule", "mtfc_lanes"), "lanedrop_eidm_incident": ("mtfc_lanes",),
    "lanedrop_eidm_levels": (), "lanedrop_eidm_peak": ("mtfc_lanes",), "lanedrop_eidm_peak_wide": ("mtfc_lanes",),
    "merge_busy": (), "merge_eidm": ("rule",), "merge_eidm_wide": (), "paper": (),
}  # fmt: skip


def test_the_committed_episode_caches_are_still_hit(tmp_path):
    """Every committed headroom cache still serves its No-VSL, DVS-Rule and lane MTFC test
    episodes with no episode run: a SimConfig field added later (the varying-traffic ones)
    must not change the repr that keys them, nor code moving between packages the name of a
    controller (issue 36)."""
    import shutil
    from pathlib import Path

    from dvs_rg.evaluation.methods import rule_policy, variant_policy
    from dvs_rg.rollout.episode_cache import Episodes
    from dvs_rg.studies.headroom_cli import TEST_SEEDS

    committed = Path(__file__).resolve().parents[1] / "benchmarks/results/headroom"
    assert sorted(COMMITTED_CACHES) == sorted(p.parent.name for p in committed.glob("*/episodes.jsonl"))
    factories = {"rule": rule_policy, "mtfc_lanes": variant_policy("mtfc_lanes")}
    for preset, methods in COMMITTED_CACHES.items():
        cache = tmp_path / preset / "episodes.jsonl"
        cache.parent.mkdir()
        shutil.copyfile(committed / preset / "episodes.jsonl", cache)
        episodes = Episodes(cache, jobs=1)
        env_cfg = EnvConfig(sim=scenario_preset(preset)[1])
        try:
            rows = episodes.run(None, env_cfg, list(TEST_SEEDS))
            for method in methods:
                assert len(episodes.run(factories[method], env_cfg, list(TEST_SEEDS))) == len(TEST_SEEDS)
        finally:
            episodes.close()
        assert episodes.computed == 0, f"{preset}: {episodes.computed} episodes were not in the cache"
        if (committed / preset / "baseline.json").is_file():
            base = json.loads((committed / preset / "baseline.json").read_text())["tts_system"]
        else:  # a preset of the state-dependent study: its No-VSL rows
            summary = json.loads((committed.parent / "state_dependent" / preset / "summary.json").read_text())
            base = [r["tts_system"] for r in summary["rows"] if r["method"] == "no_vsl"]
            assert len(base) == len(rows)
            base = sum(base) / len(base)
        assert sum(r["tts_system"] for r in rows) / len(rows) == pytest.approx(base)


def test_a_rerun_writes_the_rows_in_one_order_and_draws_each_feedback_controller_apart():
    from dvs_rg.evaluation.figures import headroom_series, headroom_series_order
    from dvs_rg.studies.headroom_summary import row_order

    rows = [{"kind": "feedback", "objective": "efficiency", "method": m} for m in ("mtfc_lanes", "rule")]
    rows += [{"kind": "per_seed", "objective": "efficiency"}, {"kind": "fixed", "objective": "safety"},
             {"kind": "fixed", "objective": "efficiency"}, {"kind": "piecewise", "objective": "efficiency"}]  # fmt: skip
    once, again = sorted(rows, key=row_order), sorted(reversed(rows), key=row_order)
    assert once == again
    assert [(r["kind"], r["objective"]) for r in once][:3] == [("fixed", "efficiency"), ("fixed", "safety"),
                                                               ("piecewise", "efficiency")]  # fmt: skip
    series = [headroom_series(r) for r in once]
    assert series == ["fixed", "fixed", "piecewise", "rule", "mtfc_lanes", "per_seed"]
    assert set(series) <= set(headroom_series_order())  # each a fixed colour


def test_the_results_pages_headroom_tables_equal_the_committed_summary():
    """docs/results/headroom.md's headroom tables are the ones the committed summary.json and
    baselines.json give (headroom_summary.headline_table, baseline_markdown): no number
    there is typed by hand or left from an older study."""
    import json

    from dvs_rg.studies.headroom_summary import baseline_markdown, headline_table

    root = Path(__file__).resolve().parents[1]
    folder = root / "benchmarks/results/headroom"
    rows = json.loads((folder / "summary.json").read_text())
    baselines = json.loads((folder / "baselines.json").read_text())
    page = (root / "docs/results/headroom.md").read_text()
    assert headline_table(rows, baselines) in page
    assert baseline_markdown(baselines) in page


def test_the_readmes_headroom_figures_are_the_committed_summarys():
    """The README's headlines quote the best fixed plans of lanedrop_eidm and the paper's
    merge: their limits, tts_system change and CI, and the paper's NPC cut, as summary.json
    has them (with the README's minus sign)."""
    import json

    root = Path(__file__).resolve().parents[1]
    rows = json.loads((root / "benchmarks/results/headroom/summary.json").read_text())
    readme = (root / "README.md").read_text()

    def pct(v: float) -> str:
        return f"{v:+.1f} %".replace("-", "−")

    for scenario in ("lanedrop_eidm", "paper"):
        (row,) = [r for r in rows if (r["scenario"], r["kind"], r["objective"]) == (scenario, "fixed", "efficiency")]
        change = f"{pct(row['tts_system_change_pct'])} [{pct(row['ci_low_pct'])}, {pct(row['ci_high_pct'])}]"
        assert change.lstrip("+") in readme, (scenario, change)
        if scenario == "lanedrop_eidm":
            assert ", ".join(f"{v:.2f}" for v in row["plan"][0]) + " m/s" in readme
        else:
            assert f"by {-row['npc_change_pct']:.1f} %" in readme
