"""The learning-curve report on hand-made run folders."""

from __future__ import annotations

import json

import pytest

from dvs_rg.report import find_runs, main, summarise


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
    from benchmarks.reproduce import comparison

    table = tmp_path / "table.csv"
    table.write_text(
        "method,episodes,tst,tst_std,awt,awt_std,bt,bt_std,npc,npc_std,return,return_std,"
        "tst_change_%,awt_change_%,bt_change_%,npc_change_%,return_change_%\n"
        "no_vsl,8,100,1,3,1,6000,1,50,1,52,1,,,,,\n"
        "rg,8,90,1,2.4,1,6060,1,45,1,53,1,-10,-20,1,-10,1.9\n"
    )
    lines = comparison(table).splitlines()
    rg = next(line for line in lines if line.startswith("| DVS-RG"))
    assert "-40.41 % / -10.00 %" in rg and "-68.44 % / -20.00 %" in rg and "53.00 ± 1.00" in rg
    td3 = next(line for line in lines if line.startswith("| DVS-TD3"))
    assert "-35.76 % / -" in td3  # a method not evaluated is shown as missing
