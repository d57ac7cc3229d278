"""The learning-curve report on hand-made run folders."""

from __future__ import annotations

import json

import pytest

from dvs_rg.evaluation.report import find_runs, main, summarise


def _run(folder, experiment, seed, returns):
    folder.mkdir(parents=True)
    (folder / "config.json").write_text(json.dumps({"experiment": experiment, "seed": seed}))
    metrics = {"tst": 10.0, "awt": 2.0, "bt": 7000.0, "npc": 5.0, "delay": 60.0}
    history = [{"iteration": 0, "eval_no_control": {"return": 50.0, **metrics}}]
    for i, r in enumerate(returns, start=1):
        history.append(
            {"iteration": i, "train": {"return": r, **metrics}, "eval": {"return": r + 1, **metrics}}
        )
    (folder / "history.json").write_text(json.dumps(history))


def test_report_groups_runs_by_experiment_and_writes_figure_and_tables(tmp_path):
    _run(tmp_path / "sweep" / "rg_seed0", "rg", 0, [50.0, 52.0])
    _run(tmp_path / "sweep" / "rg_seed1", "rg", 1, [51.0, 54.0])
    _run(tmp_path / "sweep" / "ppo_seed0", "ppo", 0, [49.0, 50.0])
    summary = summarise(find_runs([tmp_path / "sweep"]))
    assert summary["rg"]["seeds"] == [0, 1]
    assert summary["rg"]["return"] == pytest.approx([54.0, 1.0])  # final eval: 53 and 55
    assert summary["no_control"]["return"][0] == 50.0
    main([str(tmp_path / "sweep"), "--out", str(tmp_path / "report")])
    assert (tmp_path / "report" / "curves.png").stat().st_size > 10_000
    table = (tmp_path / "report" / "summary.md").read_text()
    assert "| rg | 0,1 |" in table and "| no_control |" in table


def test_report_without_runs_says_so(tmp_path):
    with pytest.raises(SystemExit, match="no run folders"):
        main([str(tmp_path), "--out", str(tmp_path / "out")])


def test_the_reproduction_sets_our_changes_beside_the_papers(tmp_path):
    """comparison.md: No-VSL in the paper's units and ours, then each method's paired change
    with its CI beside the paper's, tst_paper for the paper's TST, tts_system and trips."""
    from benchmarks.reproduce import comparison
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.evaluation.paired import paired_differences
    from dvs_rg.evaluation.tables import csv_text, table

    rows = []
    for seed in range(24):
        base = {"tst": 100.0 + seed, "tst_paper": 500.0 + seed, "awt": 3.0, "bt": 6000.0, "npc": 50.0 + seed % 3,
                "tts_system": 150.0 + seed, "trips": 4500.0, "delay": 60.0, "backlog": 100.0, "return": 52.0}
        rows.append({"method": "no_vsl", "run": "no_vsl", "seed": seed, **base})
        rg = {**base, "tst_paper": 0.9 * base["tst_paper"] + seed % 2, "tts_system": 0.95 * base["tts_system"]}
        rows.append({"method": "rg", "run": "rg_seed0", "seed": seed, **rg})
    (tmp_path / "table.csv").write_text(csv_text(table(rows)))
    (tmp_path / "paired.csv").write_text(csv_text(paired_differences(rows, COLUMNS)))
    lines = comparison(tmp_path).splitlines()
    assert lines[0].startswith("| method | TST paper / here | AWT paper / here | BT paper / here | NPC paper / here")
    no_vsl = next(line for line in lines if line.startswith("| No-VSL (24 seeds)"))
    assert "518 / 511.5" in no_vsl and "161.5 veh·h" in no_vsl  # the paper's TST beside tst_paper
    rg = next(line for line in lines if line.startswith("| DVS-RG |"))
    assert "-40.4 % / -9.9 % [-10.0, -9.8]" in rg and "-5.0 % [-5.1, -4.9]" in rg  # tst_paper; tts_system
    td3 = next(line for line in lines if line.startswith("| DVS-TD3"))
    assert "-35.8 % / -" in td3  # a method not evaluated is shown as missing
    assert not any(line.startswith("| DVS-RG, seed") for line in lines)  # no episodes.csv: no run table

    # every training seed on its own, then over the seeds: rg_seed1 saves 15 % where seed 0 saves 5 %
    seed1 = [{**r, "run": "rg_seed1", "tts_system": 0.85 * b["tts_system"]}
             for r, b in zip(rows[1::2], rows[0::2], strict=True)]  # fmt: skip
    (tmp_path / "episodes.csv").write_text(csv_text(rows + seed1))
    lines = comparison(tmp_path).splitlines()
    runs = {line.split(" | ")[0]: line for line in lines if line.startswith("| DVS-RG, ")}
    assert list(runs) == ["| DVS-RG, seed 0", "| DVS-RG, seed 1", "| DVS-RG, over 2 training seeds"]
    assert "| -5.0 % [-5.1, -4.9] |" in runs["| DVS-RG, seed 0"]
    assert "| -15.0 % [-15.3, -14.7] |" in runs["| DVS-RG, seed 1"]
    assert "| -10.0 % [-73.5, +53.5] |" in runs["| DVS-RG, over 2 training seeds"]  # t with 1 df: 12.71


def test_gain_kept_is_a_dash_where_the_fault_free_gain_is_not_real():
    from dvs_rg.evaluation.tables import gain_kept

    def entry(method, diff, lo, hi):
        return {"method": method, "tts_system_diff": diff, "tts_system_lo": lo, "tts_system_hi": hi}

    paired = {"none": [entry("real", -10.0, -14.0, -6.0), entry("noise", -1.0, -3.0, 1.0)],
              "dropout30": [entry("real", -5.0, -9.0, -1.0), entry("noise", 20.0, 15.0, 25.0)]}  # fmt: skip
    text = gain_kept(paired)
    assert "| real | dropout30 | -5.00 [-9.00, -1.00] | 50 % |" in text
    assert "| noise | dropout30 | +20.00 [+15.00, +25.00] | – |" in text
    assert "| noise | none | -1.00 [-3.00, +1.00] | – |" in text


def test_rows_of_older_journals_without_a_newer_field_write_and_read_back(tmp_path):
    from dvs_rg.evaluation.paired import read_episodes
    from dvs_rg.evaluation.tables import csv_text

    rows = [{"method": "no_vsl", "run": "no_vsl", "seed": 1, "tts_system": 2.5},
            {"method": "rg", "run": "rg_seed0", "seed": 1, "tts_system": 2.0, "jammed": 1.0}]  # fmt: skip
    (tmp_path / "episodes.csv").write_text(csv_text(rows))
    assert read_episodes(tmp_path / "episodes.csv") == rows
