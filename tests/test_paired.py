"""Paired differences against no control, on hand-made episodes."""

from __future__ import annotations

import math

import pytest

from dvs_rg.evaluation.paired import paired_differences, paired_markdown, t95


def _row(method: str, seed: int, ret: float, awt: float) -> dict:
    return {"method": method, "seed": seed, "return": ret, "awt": awt}


def test_differences_pair_by_seed_average_the_runs_and_count_the_better_seeds():
    rows = [_row("no_vsl", s, r, a) for s, r, a in [(1, 50.0, 3.0), (2, 52.0, 2.0), (3, 54.0, 4.0)]]
    # two runs of "rg": per seed their mean is baseline + (1, 2, 3) in return, -0.5 in AWT
    rows += [_row("rg", 1, 50.5, 2.0), _row("rg", 1, 51.5, 3.0)]
    rows += [_row("rg", 2, 54.0, 1.5), _row("rg", 2, 54.0, 1.5)]
    rows += [_row("rg", 3, 57.0, 3.0), _row("rg", 3, 57.0, 4.0)]
    (entry,) = paired_differences(rows, ("return", "awt"))
    assert entry["method"] == "rg" and entry["seeds"] == 3
    assert entry["return_diff"] == pytest.approx(2.0)
    half = 4.302653 * 1.0 / math.sqrt(3)  # diffs 1, 2, 3: sample std 1, t(2) = 4.302653
    assert entry["return_lo"] == pytest.approx(2.0 - half) and entry["return_hi"] == pytest.approx(2.0 + half)
    assert entry["return_diff_%"] == pytest.approx(100 * 2.0 / 52.0)
    assert entry["return_better"] == 3  # higher return is better
    assert entry["awt_diff"] == pytest.approx(-0.5)
    assert entry["awt_lo"] == entry["awt_hi"] == pytest.approx(-0.5)  # the same on every seed
    assert entry["awt_better"] == 3  # lower AWT is better
    text = paired_markdown([entry], ("return", "awt"))
    assert "| rg | 3 | +2.00 [" in text and "3/3" in text


def test_a_baseline_of_several_runs_is_averaged_per_seed_too():
    """DVS-RG − DVS-PPO with three PPO runs: each seed's baseline is the mean of its runs, not
    the last run read (which once made the graph's value +0.8 instead of -4.1 veh·h)."""
    rows = [_row("ppo", s, r, 0.0) for s in (1, 2) for r in (10.0, 20.0, 60.0)]  # per seed: mean 30
    rows += [_row("rg", s, 35.0, 0.0) for s in (1, 2)]
    (entry,) = paired_differences(rows, ("return",), baseline="ppo")
    assert entry["return_diff"] == pytest.approx(5.0)  # 35 - 30, not 35 - 60


def test_without_the_baseline_there_is_nothing_to_pair():
    assert paired_differences([_row("rg", 1, 50.0, 3.0)], ("return",)) == []


def test_t_quantiles():
    assert (
        t95(1) == pytest.approx(12.7062, abs=1e-4)
        and t95(7) == pytest.approx(2.3646, abs=1e-4)
        and t95(100) == pytest.approx(1.984, abs=1e-3)
    )
    assert math.isnan(t95(0))


def test_the_command_rewrites_paired_tables_from_an_evaluation_folder(tmp_path, capsys):
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.evaluation.paired import main

    lines = ["method,run,seed," + ",".join(COLUMNS)]
    for method, shift in (("no_vsl", 0.0), ("rg", 1.0)):
        for seed in (1, 2, 3):
            values = [str(seed + shift * (1 + seed % 2))] * len(COLUMNS)
            lines.append(f"{method},{method},{seed}," + ",".join(values))
    (tmp_path / "episodes.csv").write_text("\n".join(lines) + "\n")
    main([str(tmp_path)])
    assert "| rg | 3 | " in (tmp_path / "paired.md").read_text()
    assert "rg" in (tmp_path / "paired.csv").read_text()
    with pytest.raises(SystemExit):
        main([str(tmp_path / "nowhere")])
    assert "does not exist" in capsys.readouterr().err
    # a candidate against an incumbent, paired per seed: rg is 2, 1 and 2 above no_vsl: no_vsl − rg is −5/3
    main([str(tmp_path), "--baseline", "rg"])
    vs = (tmp_path / "paired_vs_rg.md").read_text()
    assert "method − rg" in vs and "| no_vsl | 3 | -1.67 " in vs
    assert "| rg | 3 | " in (tmp_path / "paired.md").read_text()  # the no_vsl tables stay
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--baseline", "td3"])
    assert "--baseline 'td3' is not allowed: a method of" in capsys.readouterr().err
    # two groups of one method's runs, each pooled per seed: here no_vsl's rows relabelled
    main([str(tmp_path), "--relabel", "no*=old", "rg=new", "--baseline", "old"])
    assert "| new | 3 | +1.67 " in (tmp_path / "paired_vs_old.md").read_text()
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--relabel", "td3*=x"])
    assert "matches no run" in capsys.readouterr().err


def test_across_runs_pairs_runs_by_training_seed_and_shares_a_reference_without_seeds():
    from dvs_rg.evaluation.paired import across_runs

    def rows(method, run, values):
        return [{"method": method, "run": run, "seed": s, "tts_system": v} for s, v in enumerate(values)]

    constant = rows("constant", "constant", [100.0, 110.0])  # one row per test seed, no training seed
    rg = rows("rg", "rg_seed0", [90.0, 100.0]) + rows("rg", "rg_seed1", [96.0, 106.0])
    ppo = rows("ppo", "ppo_seed0", [95.0, 105.0]) + rows("ppo", "ppo_seed1", [95.0, 105.0])
    a = across_runs(constant + rg, "rg", "constant")
    assert a["training_seeds"] == ["0", "1"] and a["diff"] == pytest.approx(-7.0)
    assert a["lo"] < -7.0 < a["hi"]
    one = across_runs(constant + rows("rg", "rg_seed0", [90.0, 100.0]), "rg", "constant")
    assert one["diff"] == pytest.approx(-10.0) and math.isnan(one["lo"])  # one run: no interval
    g = across_runs(rg + ppo, "rg", "ppo")  # run k against run k
    assert g["training_seeds"] == ["0", "1"] and g["diff"] == pytest.approx(-2.0)
