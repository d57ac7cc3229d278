"""The committed rows reproduce at today's code (``python -m dvs_rg.verify``), and a row
edited by hand is caught: the fast slice of ``make verify-results``."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from dvs_rg.evaluation import verify

ROOT = Path(__file__).resolve().parents[1]
#: A committed evaluation folder with learned runs, a fixed plan and the controllers.
FOLDER = ROOT / "benchmarks/results/learning/eval"
#: One learned run and one fixed plan: two episodes of the paper's merge.
RUNS = ["rg_seed1", "fixed[14.69,15.11,30.64,23.21,30.26]"]


@pytest.fixture
def at_root(monkeypatch):
    monkeypatch.chdir(ROOT)  # the records name their runs relative to the repository


@pytest.mark.sumo
def test_a_sample_of_a_committed_folder_reproduces_at_todays_code(at_root, capsys):
    assert verify.main([str(FOLDER), "--runs", *RUNS, "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "draw seed 3" in out and out.count("  ok ") == len(RUNS)


@pytest.mark.sumo
def test_a_row_edited_by_hand_is_named_with_the_folders_commit(at_root, tmp_path, capsys):
    copy = tmp_path / "eval"
    copy.mkdir()
    for name in ("episodes.csv", "evaluation.json", "provenance.json"):
        shutil.copy(FOLDER / name, copy / name)
    with (copy / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        if row["run"] == "rg_seed1":
            row["tts_system"] = str(float(row["tts_system"]) - 1.5)  # a better DVS-RG, by hand
    with (copy / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert verify.main([str(copy), "--runs", "rg_seed1", "--seed", "3"]) == 1
    captured = capsys.readouterr()
    commit = json.loads((FOLDER / "provenance.json").read_text())["commit"][:10]
    assert f"(provenance commit {commit})" in captured.err
    assert "DIFFERS rg_seed1 seed" in captured.out and "tts_system" in captured.out


def test_every_evaluation_folder_is_found_and_a_bad_option_is_named(capsys):
    found = verify.folders([ROOT / "benchmarks/results"])
    assert FOLDER in found and ROOT / "benchmarks/results/reproduction" in found
    with pytest.raises(SystemExit):
        verify.main(["--per-method", "0"])
    assert "--per-method=0 is not allowed" in capsys.readouterr().err


def test_differences_keep_the_metrics_that_moved():
    row = {"tts_system": 120.0, "trips": 4500.0, "jammed": 0.0}
    assert verify.differences(row, {**row}) == {}
    assert verify.differences(row, {**row, "trips": 4499.0}) == {"trips": (4500.0, 4499.0)}


def test_a_path_recorded_in_another_clone_is_read_in_this_one():
    """Records written in another worktree name its absolute paths: the part from
    ``benchmarks/results/`` on is this clone's file (the committed reproduction's record)."""
    from dvs_rg.evaluation.verify import ROOT, local

    recorded = "/elsewhere/clone/benchmarks/results/reproduction/training/rg_seed0"
    assert local(recorded) == ROOT / "benchmarks/results/reproduction/training/rg_seed0"
    assert (local(recorded) / "checkpoint.pt").is_file()
    assert local("/no/such/file.pt") == Path("/no/such/file.pt")  # nothing to map: as recorded
