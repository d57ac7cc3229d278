"""Every compared method trains for a tiny budget, evaluates into one table, and resumes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from dvs_rg.training.checkpoint import load_checkpoint
from tests.inprocess import train_here

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("td3", "ddpg", "td3lvsl", "no_vsl", "rule")


def _train(*overrides: str, multirun: bool = False) -> subprocess.CompletedProcess:
    # one SUMO worker a run: each worker process imports torch (seconds), and the two-worker
    # path is what test_train and test_env check
    cmd = [sys.executable, "-m", "dvs_rg.train", *(["-m"] if multirun else []), "smoke=true",
           "logger.progress=false", "env.num_workers=1", *overrides]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("methods") / "sweep"
    _train("+experiment=" + ",".join(METHODS), f"hydra.sweep.dir={folder}", multirun=True)
    return folder


def test_every_method_trains_through_the_same_loop(sweep):
    assert sorted(p.name for p in sweep.iterdir() if p.is_dir()) == sorted(f"{m}_seed0" for m in METHODS)
    for method in METHODS:
        state = load_checkpoint(sweep / f"{method}_seed0")
        assert state["config"]["experiment"] == method
        assert "eval" in state["history"][-1]
    learned = {m: load_checkpoint(sweep / f"{m}_seed0") for m in ("td3", "ddpg", "td3lvsl")}
    for state in learned.values():
        assert state["history"][-1]["losses"]["gradient_steps"] > 0
    # Wu et al.'s DDPG: 60 hidden units in the actor; TD3LVSL: 15 limits from 22 densities
    ddpg = learned["ddpg"]["actor"]
    assert ddpg["module.net.0.weight"].shape == (60, 44)
    lvsl = learned["td3lvsl"]["actor"]
    weights = [v for k, v in lvsl.items() if k.endswith("weight")]
    assert weights[0].shape[1] == 22 and weights[-1].shape[0] == 15


def test_evaluation_on_two_seeds_gives_every_method_and_column_and_the_figures(sweep, tmp_path):
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.evaluation.evaluate import main
    from dvs_rg.evaluation.report import main as report

    out = tmp_path / "eval"
    main([str(sweep), "--out", str(out), "--seeds", "20001", "20002", "--jobs", "2"])
    table = (out / "table.md").read_text().splitlines()
    for column in COLUMNS:
        assert column in table[0]
    assert {line.split("|")[1].strip() for line in table[2:]} == set(METHODS)
    assert len((out / "episodes.csv").read_text().splitlines()) == 1 + 2 * len(METHODS)
    report([str(sweep), "--out", str(out)])
    for figure in ("boxplots.png", "timespace.png", "curves.png"):
        assert (out / figure).stat().st_size > 10_000, figure


def test_evaluation_under_fault_profiles_writes_a_table_per_profile_and_the_robustness_table(sweep, tmp_path):
    from dvs_rg.evaluation.evaluate import main

    out = tmp_path / "faults"
    main([str(sweep / "td3_seed0"), "--out", str(out), "--seeds", "20001", "--faults", "none", "dropout30"])
    for profile in ("none", "dropout30"):
        assert (out / profile / "table.md").exists()
    text = (out / "robustness.md").read_text()
    head = text.splitlines()[0]
    assert "none: tts_system" in head and "none: return" in head and "dropout30: awt" in head
    # each method's paired change under each profile, and the share of its fault-free gain kept
    assert "| method | profile | tts_system − No-VSL [95 % CI] | gain kept |" in text
    assert "| td3 | none |" in text and "| td3 | dropout30 |" in text
    assert (out / "provenance.json").exists()


def test_an_unknown_fault_profile_names_the_known_ones(capsys):
    from dvs_rg.evaluation.evaluate import main

    with pytest.raises(SystemExit):
        main(["--out", "/tmp/unused", "--faults", "sunspots"])
    err = capsys.readouterr().err
    assert "'sunspots'" in err and "dropout10" in err and "frozen" in err


def test_td3_resume_gives_the_same_result_as_an_uninterrupted_run(sweep, tmp_path):
    full, half = sweep / "td3_seed0", tmp_path / "half"  # the sweep's job is a plain smoke run
    common = ("+experiment=td3", "smoke=true", "logger.progress=false", "env.num_workers=1")  # as _train's
    train_here(half, *common, "algo.iterations=1")  # in this process: the sweep ran the command
    train_here(tmp_path / "unused", *common, f"resume={half}")
    a, b = load_checkpoint(full), load_checkpoint(half)
    assert a["iteration"] == b["iteration"] == 2
    for name, tensor in a["learner"]["loss"].items():
        torch.testing.assert_close(b["learner"]["loss"][name], tensor, rtol=0, atol=0, msg=name)
    assert a["history"][-1]["eval"] == b["history"][-1]["eval"]


def test_every_presets_runs_can_be_rebuilt_for_evaluation():
    """The one-interval environment that reads a saved run's specs is a valid config on every
    preset: a peak's onset or an incident's length that must lie in the window once made it
    refuse every run of ``lanedrop_eidm_peak_wide`` (issue 35's evaluation)."""
    from pathlib import Path

    from dvs_rg.config.presets import scenario_preset
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import spec_window

    presets = sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "conf/scenario").glob("*.yaml"))
    assert "lanedrop_eidm_peak_wide" in presets and "lanedrop_eidm_incident" in presets
    for preset in presets:
        sim = spec_window(EnvConfig(sim=scenario_preset(preset)[1])).sim
        assert sim.steps_per_episode == 1 and sim.scenario == scenario_preset(preset)[1].scenario
