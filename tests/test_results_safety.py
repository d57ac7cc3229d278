"""Committed results are regenerated whole or not at all.

``make robustness`` and ``make learning`` stop, writing nothing, when their run folders are
missing (a fresh clone has none); every benchmark writes to ``--out DIR`` and refuses to
overwrite a record that git tracks unless given ``--force``, which ``make bench`` passes.
The make targets run here against a stub ``.venv/bin/python`` that only records its
arguments, so no simulation starts and nothing of the repository is touched.
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from benchmarks.common import RESULTS, add_wall, is_committed, load_record, parse_args, write_result

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ("env_overhead", "reset", "parallel", "train_iteration", "worker_faults", "error_latency", "worker_start",
              "ppo_trust_region")
#: Where make reproduce keeps its training runs (committed, archived once finished).
TRAINING = Path("benchmarks/results/reproduction/training")
RUNS = [f"{e}_seed{s}" for e in ("rg", "ppo") for s in (0, 1, 2)]

needs_make = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


@pytest.fixture
def sandbox(tmp_path) -> Path:
    """A folder with the stub interpreter that the Makefile calls as ``.venv/bin/python``."""
    stub = tmp_path / ".venv" / "bin" / "python"
    stub.parent.mkdir(parents=True)
    stub.write_text('#!/bin/sh\necho "$@" >> calls.log\n')
    stub.chmod(0o755)
    return tmp_path


def make(folder: Path, target: str) -> tuple[subprocess.CompletedProcess, list[str]]:
    """Run ``make target`` of the repository's Makefile in ``folder``; the stub's calls."""
    proc = subprocess.run(
        ["make", "-s", "-f", str(ROOT / "Makefile"), "-o", ".venv/.installed", target],
        cwd=folder, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    log = folder / "calls.log"
    return proc, log.read_text().splitlines() if log.exists() else []


@needs_make
def test_make_robustness_without_its_runs_stops_and_writes_nothing(sandbox):
    (sandbox / TRAINING / "rg_seed0").mkdir(parents=True)
    (sandbox / TRAINING / "rg_seed0" / "checkpoint.pt").write_bytes(b"")
    proc, calls = make(sandbox, "robustness")
    assert proc.returncode != 0
    assert "no checkpoint.pt in benchmarks/results/reproduction/training/rg_seed1" in proc.stderr
    assert "reproduction/training/rg_seed0 " not in proc.stderr  # the one that is there is not named
    assert "made by make reproduce; no results were written" in proc.stderr
    assert calls == [] and not (sandbox / "benchmarks/results/robustness").exists()


@needs_make
def test_make_robustness_evaluates_exactly_the_six_runs(sandbox):
    for run in RUNS:
        (sandbox / TRAINING / run).mkdir(parents=True)
        (sandbox / TRAINING / run / "checkpoint.pt").write_bytes(b"")
    proc, calls = make(sandbox, "robustness")
    assert proc.returncode == 0, proc.stderr
    (call,) = calls
    args = call.split()
    assert args[:2] == ["-m", "dvs_rg.evaluate"]
    assert args[2:8] == [f"benchmarks/results/reproduction/training/{run}" for run in RUNS]
    assert "--out benchmarks/results/robustness" in call


@needs_make
def test_make_learning_stops_before_report_and_evaluate_without_its_runs(sandbox):
    proc, calls = make(sandbox, "learning")  # the stub's training sweep makes no runs
    assert proc.returncode != 0
    assert "make learning: no checkpoint.pt in benchmarks/results/reproduction/training/rg_seed0" in proc.stderr
    assert [c.split()[1] for c in calls] == ["dvs_rg.train"]


@needs_make
def test_make_bench_regenerates_the_records_explicitly(sandbox):
    proc, calls = make(sandbox, "bench")
    assert proc.returncode == 0, proc.stderr
    assert [c.split()[1] for c in calls] == [f"benchmarks.{b}" for b in BENCHMARKS[:7]]
    assert all(c.split()[2:] == ["--force"] for c in calls)


@pytest.mark.parametrize("name", BENCHMARKS)
def test_a_benchmark_refuses_its_committed_record_before_it_runs(name, capsys):
    record = RESULTS / f"{name}.json"
    assert is_committed(record), f"{record} should be a committed record"
    before = record.read_bytes()
    module = importlib.import_module(f"benchmarks.{name}")
    with pytest.raises(SystemExit) as exc:
        module.main([])  # refused at argument parsing: no simulation, no training
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"{name}.json is a committed record (tracked by git)" in err
    assert "--out DIR" in err and "--force" in err
    assert record.read_bytes() == before


def test_out_and_force_are_accepted(tmp_path):
    args = parse_args(argparse.ArgumentParser(), "reset", ["--out", str(tmp_path)])
    assert args.out == tmp_path and not args.force
    assert parse_args(argparse.ArgumentParser(), "reset", ["--force"]).force


def test_write_result_refuses_a_tracked_record_unless_forced(tmp_path, capsys):
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(repo)]
    subprocess.run([*git, "init", "-q"], check=True)
    (repo / "reset.json").write_text("{}\n")
    subprocess.run([*git, "add", "reset.json"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "record"], check=True)
    (repo / "parallel.json").write_text("{}\n")  # untracked: the user's own output
    with pytest.raises(FileExistsError, match="reset.json is a committed record"):
        write_result("reset", {"x": 1}, argparse.Namespace(out=repo, force=False))
    assert (repo / "reset.json").read_text() == "{}\n"
    write_result("parallel", {"x": 2}, argparse.Namespace(out=repo, force=False))
    assert json.loads((repo / "parallel.json").read_text())["x"] == 2
    path = write_result("reset", {"x": 3}, argparse.Namespace(out=repo, force=True, argv=["--force"]))
    record = json.loads(path.read_text())
    assert record["x"] == 3 and record["command"] == "python -m benchmarks.reset --force"
    assert f"written: {path}" in capsys.readouterr().out
    write_result("reset", {"x": 4}, argparse.Namespace(out=tmp_path / "elsewhere", force=False))
    assert json.loads((tmp_path / "elsewhere" / "reset.json").read_text())["x"] == 4


def test_write_result_without_arguments_refuses_the_committed_records():
    with pytest.raises(FileExistsError, match="committed record"):
        write_result("reset", {"x": 1})


def test_the_other_benchmarks_still_import_and_parse(capsys):
    for name in ("congested", "reproduce"):
        with pytest.raises(SystemExit) as exc:
            importlib.import_module(f"benchmarks.{name}").main(["--help"])
        assert exc.value.code == 0
        assert f"python -m benchmarks.{name}" in capsys.readouterr().out


def test_congested_refuses_a_policy_that_is_not_a_file_before_training(tmp_path, capsys):
    """An override after --policy is swallowed by it: the command must stop at once, not
    train for hours without the override and then fail at the evaluation."""
    from benchmarks.congested import main

    for argv, said in (
        (["--policy", "policies/lanedrop_eidm/rg_seed0.pt", "algo.lr=1e-3"], "looks like a Hydra override"),
        (["--policy", str(tmp_path / "missing.pt")], "missing.pt is not a file"),
    ):
        with pytest.raises(SystemExit) as exc:
            main(["--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "out"), *argv])
        assert exc.value.code == 2
        assert said in capsys.readouterr().err
    assert not (tmp_path / "runs").exists() and not (tmp_path / "out").exists()


def test_a_stage_run_in_two_calls_records_the_seconds_of_both(tmp_path):
    """An evaluation that reuses kept episodes runs in several calls; its record keeps their sum."""
    path = tmp_path / "study.json"
    record = load_record(path)
    add_wall(record["wall_s"], "evaluate", 873.5)
    path.write_text(json.dumps(record))
    again = load_record(path)
    add_wall(again["wall_s"], "evaluate", 126.5)
    add_wall(again["wall_s"], "state_value_run", 10.0)
    assert again["wall_s"] == {"evaluate": 1000.0, "state_value_run": 10.0}
