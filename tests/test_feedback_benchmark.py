"""``benchmarks.feedback`` finds planted differences: learners against the feedback study's
references, per run and over training seeds, the graph's value, and the time to solution."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks import feedback


def _rows(method: str, run: str, tts: np.ndarray) -> list[dict]:
    return [{"method": method, "run": run, "seed": 20001 + i, "tts_system": float(v), "trips": 1000.0,
             "tst": 1.0, "awt": 1.0} for i, v in enumerate(tts)]  # fmt: skip


def test_learners_are_paired_with_the_references_and_the_graph_value_is_found():
    rng = np.random.default_rng(0)
    base = 300 + 30 * rng.standard_normal(24)
    references = _rows("no_vsl", "no_vsl", base) + _rows("constant", "constant", base - 10)
    for name, offset in (("clock", -20), ("switch", -28), ("oracle", -26), ("mtfc_lanes", -19)):
        references += _rows(name, name, base + offset)
    learned = _rows("no_vsl", "no_vsl", base)
    for k, offset in enumerate((-31.0, -29.0, -30.0)):  # DVS-RG: 20 veh·h under the constant plan
        learned += _rows("rg_feedback", f"rg_feedback_seed{k}", base + offset + rng.normal(0, 0.5, 24))
    for k in range(3):  # DVS-PPO: the constant plan's level
        learned += _rows("ppo_feedback", f"ppo_feedback_seed{k}", base - 10 + rng.normal(0, 0.5, 24))
    rows = feedback.joined(learned, [{**r} for r in references])
    out = feedback.compare(rows, ["rg_feedback", "ppo_feedback"])
    rg = next(e for e in out["mean_over_runs"]["constant"] if e["method"] == "rg_feedback")
    assert rg["tts_system_diff"] == pytest.approx(-20.0, abs=0.5) and rg["tts_system_hi"] < 0
    runs = {e["method"]: e for e in out["per_run"]["switch"]}
    assert runs["rg_feedback_seed1"]["tts_system_diff"] == pytest.approx(-1.0, abs=0.5)
    graph = out["graph_value"][0]
    assert graph["method"] == "rg_feedback" and graph["tts_system_diff"] == pytest.approx(-20.0, abs=0.5)
    across = out["graph_value_over_training_seeds"]
    assert across["diff"] == pytest.approx(-20.0, abs=0.5) and across["hi"] < 0
    summary = {"comparison": out, "state_value": {}, "time_to_solution": {}}
    assert "| rg_feedback_seed2 |" in feedback.markdown(summary)


def test_other_no_vsl_episodes_are_refused():
    learned = _rows("no_vsl", "no_vsl", np.array([300.0, 310.0]))
    references = _rows("no_vsl", "no_vsl", np.array([300.0, 311.0]))
    with pytest.raises(SystemExit, match="differ from the feedback study"):
        feedback.joined(learned, references)


def test_time_to_solution_is_the_first_validation_at_the_constant_plans_level(tmp_path):
    history = [{"iteration": 0, "eval": {"tts_system": 290.0}},
               {"iteration": 1, "timing": {"collect_s": 60.0, "update_s": 0.0}},
               {"iteration": 10, "timing": {"collect_s": 60.0, "update_s": 0.0, "validation_s": 60.0},
                "eval": {"tts_system": 281.0}},
               {"iteration": 20, "timing": {"collect_s": 60.0, "update_s": 0.0}, "eval": {"tts_system": 279.0}}]  # fmt: skip
    (tmp_path / "history.json").write_text(json.dumps(history))
    (tmp_path / "config.json").write_text(json.dumps({"algo": {"episodes_per_iteration": 2}, "env": {"num_workers": 2}}))
    found = feedback.time_to_solution(tmp_path, 280.0)
    assert found["iteration"] == 20 and found["episodes"] == 80 and found["wall_min"] == 4.0
    assert feedback.time_to_solution(tmp_path, 270.0) is None
    # beating its start: the first selected validation after iteration 0 (the start is selected too)
    history[0]["selected"] = True
    history[2]["selected"] = False
    history[3]["selected"] = True
    (tmp_path / "history.json").write_text(json.dumps(history))
    beat = feedback.time_to_beat_start(tmp_path)
    assert beat["iteration"] == 20 and beat["validation_tts_system"] == 279.0
    history[3]["selected"] = False
    (tmp_path / "history.json").write_text(json.dumps(history))
    assert feedback.time_to_beat_start(tmp_path) is None


def test_shipped_policies_are_named_relative_to_the_repository(tmp_path, monkeypatch):
    """A record lists the shipped files as repository paths, not as one checkout's folders;
    a destination outside the repository is named as given."""
    from benchmarks import congested

    repo = tmp_path / "repo"
    runs = [tmp_path / "runs" / "rg_feedback_seed0", tmp_path / "runs" / "ppo_congested_seed1"]
    for run in runs:
        run.mkdir(parents=True)
        (run / "policy.pt").write_bytes(run.name.encode())
    (tmp_path / "runs" / "unfinished_seed2").mkdir()  # no policy.pt: nothing to ship
    monkeypatch.setattr(congested, "ROOT", repo.resolve())
    inside = congested.ship_policies([*runs, tmp_path / "runs" / "unfinished_seed2"], repo / "policies" / "p")
    assert inside == ["policies/p/ppo_seed1.pt", "policies/p/rg_feedback_seed0.pt"]
    assert (repo / "policies" / "p" / "ppo_seed1.pt").read_bytes() == b"ppo_congested_seed1"
    outside = congested.ship_policies(runs[:1], tmp_path / "elsewhere")
    assert outside == [str(tmp_path / "elsewhere" / "rg_feedback_seed0.pt")]


def test_the_table_stage_rewrites_the_committed_tables_and_the_record_covers_them(tmp_path, capsys):
    """``--stage table`` on a copy of the committed study gives its table.md back unchanged,
    and the folder's record still covers every file in it."""
    import shutil

    from dvs_rg.core import provenance

    committed = feedback.ROOT / "benchmarks" / "results" / "feedback"
    out = tmp_path / "feedback"
    (out / "eval").mkdir(parents=True)
    for name in ("summary.json", "table.md", "feedback.json", "provenance.json"):
        shutil.copy(committed / name, out / name)
    shutil.copy(committed / "eval" / "episodes.csv", out / "eval" / "episodes.csv")
    (out / "table.md").write_text("edited by hand\n")
    feedback.main(["--stage", "table", "--out", str(out)])
    assert (out / "table.md").read_text() == (committed / "table.md").read_text()
    record = json.loads((out / "provenance.json").read_text())
    assert record["digest"] == provenance.digest(out) and record["command"].startswith("python -m benchmarks.feedback")
