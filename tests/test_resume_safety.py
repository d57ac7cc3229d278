"""A run folder is never changed by a command that then refuses: ``resume=`` checks the
checkpoint, the run's experiment, seed, smoke and settings, and the budget first; a
resume goes on in the run's own folder and leaves no other; every run names its folder."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dvs_rg.training.checkpoint import load_checkpoint

ROOT = Path(__file__).resolve().parents[1]


def _train(cwd: Path, *overrides: str, timeout: int = 300) -> subprocess.CompletedProcess:
    """``python -m dvs_rg.train OVERRIDES`` from ``cwd`` (where its default outputs/ would go),
    with one SUMO worker (each worker process imports torch: seconds a command)."""
    cwd.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "dvs_rg.train", "env.num_workers=1", *overrides]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def _snapshot(folder: Path) -> dict[str, tuple[int, str]]:
    """Every file under ``folder``: its modification time and a hash of its bytes."""
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """An rg smoke run stopped after 1 of its 2 iterations: resumable, or complete at 1. It
    starts with ``resume=auto`` in an empty folder, as a sweep's first run does."""
    base = tmp_path_factory.mktemp("resume")
    out = base / "run"
    proc = _train(base / "cwd", "+experiment=rg", "smoke=true", "algo.iterations=1", "resume=auto",
                  f"hydra.run.dir={out}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, proc


@pytest.fixture
def run_copy(smoke_run, tmp_path) -> Path:
    """A copy of the smoke run for one test (times kept), that the test may change."""
    return Path(shutil.copytree(smoke_run[0], tmp_path / "run"))


def test_a_smoke_run_says_where_it_writes_at_the_start_and_the_end(smoke_run):
    out, proc = smoke_run
    lines = [line for line in proc.stdout.splitlines() if line.startswith(f"[dvs_rg] run folder: {out}")]
    assert len(lines) == 2, proc.stdout
    assert "training for 1" in lines[0] and "complete: 1 iteration" in lines[1]
    assert "run folder" in (out / "train.log").read_text()


@pytest.mark.parametrize(
    "overrides, message",
    [
        # the README's resume command without smoke=true: not a 50-iteration run of the smoke checkpoint
        ([], "is another run: it was started with smoke=true (this command: smoke=false)"),
        (["smoke=true", "+experiment=ppo"],
         "it was started with +experiment=rg (this command: +experiment=ppo)"),
        # complete at 1 iteration, but under another experiment: not "nothing to do"
        (["smoke=true", "+experiment=ppo", "algo.iterations=1"], "it was started with +experiment=rg"),
        (["smoke=true", "+experiment=rg", "seed=1"], "it was started with seed=0 (this command: seed=1)"),
        (["smoke=true", "+experiment=rg", "algo.lr=0.001"],
         "this command changes the run's settings: algo.lr=0.001 (the run: 0.0003); drop those overrides"),
    ],
)  # fmt: skip
def test_a_resume_that_is_not_the_same_run_is_refused_and_changes_nothing(
    run_copy, tmp_path, overrides, message
):
    before = _snapshot(run_copy)
    extra = [] if any(o.startswith("+experiment") for o in overrides) else ["+experiment=rg"]
    proc = _train(tmp_path / "cwd", *extra, *overrides, f"resume={run_copy}", timeout=120)
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and message in proc.stderr, proc.stderr[-3000:]
    if "started with" in message:
        assert f"resume it with +experiment=rg seed=0 smoke=true resume={run_copy}" in proc.stderr
    else:
        assert "resume_with_changes=true" in proc.stderr
    assert _snapshot(run_copy) == before  # config.json included: report still lists an rg run
    assert list((tmp_path / "cwd").iterdir()) == []  # no outputs/<exp>/seed<k>/<time>/ left


def test_resume_with_changes_goes_on_in_the_runs_own_folder_and_leaves_no_other(run_copy, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    proc = _train(tmp_path / "cwd", "+experiment=rg", "smoke=true", "algo.lr=0.001", "resume_with_changes=true",
                  f"resume={run_copy}", f"hydra.run.dir={elsewhere}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "resuming with changed settings (resume_with_changes=true): algo.lr=0.001" in proc.stdout
    assert f"[dvs_rg] run folder: {run_copy} (rg, seed 0, smoke: resuming at iteration 1 of 2)" in proc.stdout
    assert f"[dvs_rg] run folder: {run_copy} (complete: 2 iterations)" in proc.stdout
    state = load_checkpoint(run_copy)
    assert state["iteration"] == 2 and state["config"]["algo"]["lr"] == 0.001
    assert "resuming at iteration 1 of 2" in (run_copy / "train.log").read_text()
    assert not elsewhere.exists()  # Hydra's folder for the job held only .hydra/: gone
    assert list((tmp_path / "cwd").iterdir()) == []


def test_a_checkpoint_that_does_not_fit_is_refused_before_anything_is_written(run_copy, tmp_path):
    before = _snapshot(run_copy)
    proc = _train(tmp_path / "cwd", "+experiment=rg", "smoke=true", "model.embed_dim=16",
                  "resume_with_changes=true", f"resume={run_copy}")  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "do not fit this run's config" in proc.stderr
    assert _snapshot(run_copy) == before
    assert list((tmp_path / "cwd").iterdir()) == []


def test_resume_auto_of_a_complete_run_does_nothing_and_keeps_its_hydra_record(run_copy, tmp_path):
    before = _snapshot(run_copy)
    proc = _train(tmp_path / "cwd", "+experiment=rg", "smoke=true", "algo.iterations=1", "resume=auto",
                  f"hydra.run.dir={run_copy}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"[dvs_rg] run folder: {run_copy} is complete (1 iteration): nothing to do" in proc.stdout
    after = _snapshot(run_copy)
    assert {k: v for k, v in after.items() if k != "train.log"} == {
        k: v for k, v in before.items() if k != "train.log"
    }


def test_resume_auto_in_an_empty_folder_starts_fresh(smoke_run):
    out, proc = smoke_run
    assert f"[dvs_rg] run folder: {out} (rg, seed 0, smoke: training for 1)" in proc.stdout
    assert load_checkpoint(out)["iteration"] == 1


#: 200 iterations of 4 decisions, a checkpoint each: a run that is still going when it is stopped.
LONG_TINY_RUN = ["env.sim.window_begin=3000", "env.sim.window_end=3120", "algo.iterations=200", "algo.epochs=1",
                 "env.eval_demand_seeds=[10001]", "env.demand_pool=2", "logger.eval_every=1000",
                 "logger.checkpoint_every=1", "logger.progress=false"]  # fmt: skip


@pytest.mark.parametrize("how", ["sigterm", "ctrl-c"])
def test_a_stopped_run_closes_its_workers_keeps_its_checkpoint_and_says_so(tmp_path, how):
    """``kill PID`` (a scheduler's stop, a timeout, ``pkill``) is an interruption like Ctrl-C:
    the run closes its worker processes (they used to outlive it, idle, for as long as the
    machine ran), keeps its last checkpoint and says how to go on in one line, without the
    workers' tracebacks (a terminal's Ctrl-C reaches them too); exit 143 or 130."""
    import signal

    from tests.drills import stop_after_checkpoint

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "dvs_rg.train", "+experiment=rg", *LONG_TINY_RUN, f"hydra.run.dir={out}"]
    code, err = stop_after_checkpoint(cmd, ROOT, out, how)
    name = "SIGTERM" if how == "sigterm" else "Ctrl-C"
    assert code == (128 + signal.SIGTERM if how == "sigterm" else 130), err[-2000:]
    assert "Traceback" not in err and f"stopped by {name}" in err and "resume=auto" in err, err[-2000:]
    assert 1 <= load_checkpoint(out / "checkpoint.pt", resume=True)["iteration"] < 200
