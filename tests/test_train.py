"""Tiny-budget training in a subprocess: TensorBoard events, checkpoints, exact resume."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from dvs_rg.core.errors import ConfigError
from dvs_rg.training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from tests.inprocess import train_here

ROOT = Path(__file__).resolve().parents[1]


def _train(tmp_path: Path, name: str, *overrides: str, smoke: bool = True) -> Path:
    out = tmp_path / name
    cmd = [sys.executable, "-m", "dvs_rg.train", "+experiment=rg", f"smoke={smoke}",
           f"hydra.run.dir={out}", *overrides]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-3000:]
    if out.is_dir():  # a resume writes into the run it resumes, not here
        (out / "stderr.txt").write_text(proc.stderr)  # what the run printed there (warnings)
    return out


@pytest.fixture(scope="module")
def full_run(rg_smoke_run) -> Path:
    return rg_smoke_run


def test_training_writes_tensorboard_events_checkpoint_and_history(full_run):
    events = EventAccumulator(str(full_run / "tensorboard"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    for tag in ["charts/return", "charts/awt", "charts/v_ma", "charts/npc_share", "charts/limit_mean",
                "charts/limit_lane4", "losses/loss_objective", "losses/kl", "losses/kl_coef", "losses/clip_fraction", "losses/entropy",
                "losses/explained_variance", "timing/steps_per_s", "eval/return", "eval/awt",
                "eval_no_control/awt"]:  # fmt: skip
        assert tag in tags, tag
    for tag in ["charts/tts_system", "charts/trips", "charts/tst_paper", "eval/tts_system"]:
        assert tag in tags, tag
    # one TensorBoard run per job: the hparams live in the run's own folder, no sub-run
    assert [p for p in (full_run / "tensorboard").iterdir() if p.is_dir()] == []
    assert "hparam/final_eval_return" in tags
    # the same scalars in CSV (torchrl's CSVLogger)
    lines = (full_run / "csv" / "scalars" / "charts" / "tts_system.csv").read_text().splitlines()
    assert [int(line.split(",")[0]) for line in lines] == [1, 2]
    state = load_checkpoint(full_run)
    assert state["iteration"] == 2 and state["config"]["experiment"] == "rg"
    history = json.loads((full_run / "history.json").read_text())
    assert [r["iteration"] for r in history] == [0, 1, 2]
    assert "eval" in history[-1]
    # the iteration's wall time split: SUMO and its readings on the critical path, the rest
    for timing in [r["timing"] for r in history if "timing" in r]:
        assert 0 < timing["readings_s"] < timing["sumo_s"] <= timing["critical_s"]
        assert 1 < timing["floor_over_sumo"] < timing["iteration_over_sumo"]
        assert timing["pipeline_s"] > 0
    assert "timing/floor_over_sumo" in tags


def test_resume_gives_the_same_result_as_an_uninterrupted_run(full_run, tmp_path):
    half = train_here(tmp_path / "half", "+experiment=rg", "smoke=true", "algo.iterations=1")  # the CLI ran full_run
    assert load_checkpoint(half)["iteration"] == 1
    train_here(tmp_path / "resumed", "+experiment=rg", "smoke=true", "algo.iterations=2", f"resume={half}")
    resumed, full = load_checkpoint(half), load_checkpoint(full_run)
    assert resumed["iteration"] == 2
    _assert_same_tensors(resumed["actor"], full["actor"])
    _assert_same_tensors(resumed["learner"]["loss"], full["learner"]["loss"])  # critic and λ too
    assert _learning(resumed["history"]) == _learning(full["history"])
    assert resumed["history"][-1]["eval"] == full["history"][-1]["eval"]


def _assert_same_tensors(got: dict, want: dict) -> None:
    assert got.keys() == want.keys()
    for name, tensor in want.items():
        torch.testing.assert_close(got[name], tensor, rtol=0, atol=0, msg=name)


def _learning(history: list[dict]) -> list[dict]:
    """What training did each iteration (the stopped run also evaluated where it stopped)."""
    keep = ("iteration", "frames", "train", "losses", "eval_no_control")
    return [{k: r[k] for k in keep if k in r} for r in history]


GOOD = {"actor": {}, "iteration": 3, "frames": 0,
        "config": {"env": {}, "model": {}, "algo": {}, "experiment": "rg", "seed": 0}}  # fmt: skip


def test_truncated_and_foreign_checkpoints_get_clear_errors(tmp_path):
    good = save_checkpoint(tmp_path / "checkpoint.pt", GOOD)
    assert load_checkpoint(good)["iteration"] == 3
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_checkpoint(truncated)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(2)}, foreign)
    with pytest.raises(CheckpointError, match="not a dvs-rg checkpoint"):
        load_checkpoint(foreign)
    with pytest.raises(CheckpointError, match="no checkpoint there"):
        load_checkpoint(tmp_path / "missing")


@pytest.fixture(scope="module")
def flat_sweep(tmp_path_factory) -> Path:
    """One multirun, one process: DVS-PPO (flat limits) and VS-PPO (one shared limit), seeds 0 and 1."""
    sweep = tmp_path_factory.mktemp("multirun") / "sweep"
    cmd = [sys.executable, "-m", "dvs_rg.train", "-m", "seed=0,1", "+experiment=ppo,vs_ppo", "smoke=true",
           "algo.iterations=1", f"hydra.sweep.dir={sweep}"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return sweep


@pytest.mark.parametrize("experiment", ["ppo", "vs_ppo"])
def test_flat_and_shared_limit_experiments_train(flat_sweep, experiment):
    state = load_checkpoint(flat_sweep / f"{experiment}_seed0")
    assert state["config"]["experiment"] == experiment
    action_dim = 1 if experiment == "vs_ppo" else 5
    # the actor's last layer outputs loc and scale per action dimension
    last = [v for k, v in state["actor"].items() if k.endswith("bias")][-1]
    assert last.shape == (2 * action_dim,)


def test_multirun_puts_one_job_per_experiment_and_seed_in_one_sweep_folder(flat_sweep):
    jobs = sorted(p.name for p in flat_sweep.iterdir() if p.is_dir())
    assert jobs == ["ppo_seed0", "ppo_seed1", "vs_ppo_seed0", "vs_ppo_seed1"]
    for job in jobs:
        state = load_checkpoint(flat_sweep / job)
        assert state["config"]["seed"] == int(job[-1]) and state["config"]["experiment"] == job[: -len("_seed0")]
        assert list((flat_sweep / job / "tensorboard").glob("events.out.tfevents.*"))


def test_an_unknown_or_missing_logger_backend_is_named():
    from dvs_rg.config.schemas import LoggerConfig
    from dvs_rg.core.errors import ConfigError

    with pytest.raises(ConfigError, match=r"logger.backend='neptune' is not allowed: one of \('tensorboard'"):
        LoggerConfig(backend="neptune")
    import importlib.util

    if importlib.util.find_spec("wandb") is None:
        with pytest.raises(ConfigError, match="needs the wandb package"):
            LoggerConfig(backend="wandb")


def test_evaluation_of_a_trained_run_against_no_control(full_run, tmp_path):
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.evaluation.evaluate import main

    out = tmp_path / "eval"
    main(
        [str(full_run), "--out", str(out), "--seeds", "20001", "20002", "--fixed", "22,22,30.76,30.76,30.76"]
    )
    lines = (out / "episodes.csv").read_text().splitlines()
    assert len(lines) == 1 + 8  # header, 2 seeds x (no_vsl, rule, fixed, rg)
    table = (out / "table.md").read_text()
    for column in COLUMNS:
        assert column in table.splitlines()[0]
    rows = {line.split("|")[1].strip() for line in table.splitlines()[2:]}
    assert rows == {"no_vsl", "rule", "fixed[22,22,30.76,30.76,30.76]", "rg"}
    assert "%)" in table  # the change against No-VSL
    paired = (out / "paired.md").read_text().splitlines()
    assert {line.split("|")[1].strip() for line in paired[2:]} == rows - {"no_vsl"}
    for figure in ("boxplots.png", "timespace.png"):
        assert (out / figure).stat().st_size > 10_000


def test_best_pt_holds_the_policy_of_the_best_validation_return(tmp_path):
    """Validation every iteration on two seeds in 2 processes gives the scores that one
    process gives (the last policy validated again here), and best.pt holds the iteration
    whose validation return is the highest, the initial policy (iteration 0) a candidate."""
    common = ("logger.eval_every=1", "env.eval_demand_seeds=[10001,10002]", "seed=3", "env.sim.window_end=3240",
              "algo.iterations=2", "algo.epochs=2", "algo.minibatch_size=8", "env.demand_pool=2",
              "logger.progress=false", "logger.eval_jobs=2")  # fmt: skip
    run = train_here(tmp_path / "jobs2", "+experiment=rg", *common)
    history = json.loads((run / "history.json").read_text())
    validated = [r for r in history if "eval" in r]
    assert [r["iteration"] for r in validated] == [0, 1, 2]
    evals = [r["eval"] for r in validated]

    from dvs_rg.evaluation.methods import load_run, policy_file
    from dvs_rg.rollout.runner import run_all

    last = load_run(run, "last")
    rows = [row for row, _ in run_all([("eval", "eval", last.policy, last.env_cfg)], [10001, 10002], None, jobs=1)]
    assert {k: float(np.mean([r[k] for r in rows])) for k in evals[-1]} == evals[-1]  # in one process

    best = load_checkpoint(run / "best.pt")
    returns = [e["return"] for e in evals]
    assert best["iteration"] == returns.index(max(returns))
    assert best["eval"] == evals[best["iteration"]]
    assert [r.get("selected", False) for r in validated][best["iteration"]]
    assert all(len(r["eval_seeds"]) == 2 for r in validated)
    if best["iteration"] == 2:
        _assert_same_tensors(best["actor"], load_checkpoint(run)["actor"])
    assert policy_file(run) == run / "best.pt"
    assert policy_file(run, "last") == run / "checkpoint.pt"
    (run / "best.pt").unlink()
    assert policy_file(run) == run / "checkpoint.pt"  # runs from before best.pt: the last policy


def test_an_unknown_checkpoint_choice_is_refused(tmp_path):
    from dvs_rg.core.errors import ConfigError
    from dvs_rg.evaluation.methods import policy_file

    with pytest.raises(ConfigError, match="checkpoint='first' is not allowed"):
        policy_file(tmp_path, "first")


def test_runs_of_one_name_from_two_sweeps_keep_apart_in_the_table():
    from dvs_rg.evaluation.methods import Method, unique_names

    runs = [Method("rg_seed0", "rg", None, None), Method("rg_seed0", "rg", None, None),
            Method("ppo_seed0", "ppo", None, None)]  # fmt: skip
    dirs = [Path("sweepA/rg_seed0"), Path("sweepB/rg_seed0"), Path("sweepA/ppo_seed0")]
    assert [r[0] for r in unique_names(runs, dirs)] == ["sweepA/rg_seed0", "sweepB/rg_seed0", "ppo_seed0"]


def test_an_archived_run_is_small_complete_and_refuses_to_train_on(full_run, tmp_path):
    import shutil

    from dvs_rg.training.archive import archive_all, archive_run

    run = tmp_path / "run"
    shutil.copytree(full_run, run)
    before = (run / "checkpoint.pt").stat().st_size
    whole = load_checkpoint(run / "checkpoint.pt", resume=True)
    assert whole["learner"]  # optimisers and more: what only further training reads
    partial = tmp_path / "partial"
    partial.mkdir()
    save_checkpoint(partial / "checkpoint.pt", {**whole, "iteration": 1})
    assert archive_all([tmp_path]) == {partial: "in progress (iteration 1 of 2): kept whole", run: "archived"}
    assert load_checkpoint(partial / "checkpoint.pt", resume=True)["learner"]  # the next session resumes it
    state = load_checkpoint(run / "checkpoint.pt", resume=True)
    assert state["learner"] == {} and state["archived"] and (run / "checkpoint.pt").stat().st_size < before / 2
    # one copy of the actor is left: the selected one, in policy.pt (best.pt held it twice)
    assert state["actor"] == {} and state["actor_in"] == "policy.pt" and not (run / "best.pt").exists()
    assert sorted(p.name for p in run.glob("*.pt")) == ["checkpoint.pt", "policy.pt"]
    from dvs_rg.evaluation.methods import load_run

    _assert_same_tensors(load_run(run).policy.state_dict(), load_checkpoint(full_run / "best.pt")["actor"])
    with pytest.raises(ConfigError, match="archived .* keeps only its selected policy"):
        load_run(run, "last")
    assert state["history"] == whole["history"] and archive_run(run) == "already archived"
    # a rerun of the sweep sees it complete; training it further is refused with the reason
    cmd = [sys.executable, "-m", "dvs_rg.train", "+experiment=rg", "smoke=true", f"hydra.run.dir={run}"]
    proc = subprocess.run([*cmd, "resume=auto"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "is complete" in proc.stdout + proc.stderr, proc.stderr[-2000:]
    # (smoke caps a run at 2 iterations: the archived run is made to look one short of its budget)
    save_checkpoint(run / "checkpoint.pt", {**{k: v for k, v in state.items() if k not in ("format", "version")},
                                            "iteration": 1})  # fmt: skip
    proc = subprocess.run([*cmd, "resume=auto"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "was archived once finished" in proc.stderr, proc.stderr[-2000:]
