"""The policy file for sharing: written beside best.pt, evaluated like a run, refused when
it was trained on another scenario or lane layout, or when it holds a crafted pickle."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from dvs_rg.sim.config import SimConfig
from dvs_rg.training.checkpoint import CheckpointError, load_checkpoint
from dvs_rg.training.policy import FORMAT, VERSION, fingerprint, load_policy

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def smoke_run(rg_smoke_run) -> Path:
    return rg_smoke_run


def _edited(smoke_run: Path, tmp_path: Path, **fingerprint_changes) -> Path:
    """A copy of the run's policy.pt whose fingerprint says something else."""
    state = torch.load(smoke_run / "policy.pt", weights_only=True)
    state["fingerprint"].update(fingerprint_changes)
    path = tmp_path / "shared" / "policy.pt"
    path.parent.mkdir(exist_ok=True)
    torch.save(state, path)
    return path


def test_training_writes_a_policy_file_beside_best_pt_that_holds_only_what_sharing_needs(smoke_run):
    state = load_policy(smoke_run / "policy.pt")
    assert set(state) == {"format", "version", "actor", "config", "fingerprint"}
    assert (state["format"], state["version"]) == (FORMAT, VERSION)
    assert set(state["config"]) == {"env", "model", "algo", "experiment", "seed"}
    assert state["config"]["algo"] == {"name": "ppo"} and state["config"]["experiment"] == "rg"
    assert state["config"]["env"]["sim"]["window_end"] == 3240  # the smoke window
    best = load_checkpoint(smoke_run / "best.pt")
    assert state["actor"].keys() == best["actor"].keys()
    for name, tensor in best["actor"].items():
        torch.testing.assert_close(state["actor"][name], tensor, rtol=0, atol=0, msg=name)
    assert state["fingerprint"] == fingerprint(SimConfig(window_end=3240))
    assert state["fingerprint"]["controlled_lanes"] == ["m5_0", "m5_1", "m5_2", "m5_3", "m5_4"]
    assert len(state["fingerprint"]["lane_ids"]) == 22
    # no learner, optimiser, critic or history travels with it
    assert (smoke_run / "policy.pt").stat().st_size < (smoke_run / "checkpoint.pt").stat().st_size


def test_evaluate_a_policy_file_like_a_run(smoke_run, tmp_path):
    from dvs_rg.evaluation.evaluate import main

    out = tmp_path / "eval"
    main(["--policy", str(smoke_run / "policy.pt"), "--seeds", "20001", "--out", str(out)])
    rows = (out / "table.csv").read_text().splitlines()
    assert {line.split(",")[0] for line in rows[1:]} == {"no_vsl", "rule", "rg"}
    assert (out / "timespace.png").stat().st_size > 10_000
    # the same numbers as evaluating the run folder (its best.pt): one actor, one action path
    main([str(smoke_run), "--seeds", "20001", "--out", str(tmp_path / "run")])
    by_policy = [line for line in (out / "episodes.csv").read_text().splitlines() if line.startswith("rg,")]
    by_run = [
        line
        for line in (tmp_path / "run" / "episodes.csv").read_text().splitlines()
        if line.startswith("rg,")
    ]
    assert by_policy == by_run and len(by_policy) == 1


def test_a_policy_of_another_scenario_is_refused_naming_it(smoke_run, tmp_path):
    from dvs_rg.evaluation.evaluate import main
    from dvs_rg.evaluation.methods import load_policy_method

    lanedrop = fingerprint(SimConfig(scenario="lanedrop"))
    path = _edited(smoke_run, tmp_path, **lanedrop)
    with pytest.raises(CheckpointError) as info:
        load_policy_method(path)
    message = str(info.value)
    assert "policy.pt was trained on scenario 'lanedrop'" in message
    assert (
        f"({len(lanedrop['lane_ids'])} state lanes, {len(lanedrop['controlled_lanes'])} controlled" in message
    )
    assert "but its config builds 'merge' (22 state lanes, 5 controlled: m5_0..m5_4) here" in message
    with pytest.raises(SystemExit):  # the command line stops before SUMO starts, with that message
        main(["--policy", str(path), "--seeds", "20001", "--out", str(tmp_path / "eval")])
    assert not (tmp_path / "eval").exists()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"lane_ids": "drop m5_4"}, r"the lane layout differs: .*\(state lanes new here: \['m5_4'\]\)"),
        ({"controlled_lanes": ["m5_0", "m5_1"]}, r"controlled lanes new here: \['m5_2', 'm5_3', 'm5_4'\]"),
        (
            {"network_hash": "0123456789abcdef"},
            r"network of scenario 'merge' differs \(hash 0123456789abcdef vs",
        ),
    ],
)
def test_a_policy_of_another_lane_layout_or_network_is_refused(smoke_run, tmp_path, change, message):
    from dvs_rg.evaluation.methods import load_policy_method

    if change.get("lane_ids") == "drop m5_4":
        change = {"lane_ids": [lane for lane in fingerprint(SimConfig())["lane_ids"] if lane != "m5_4"]}
    with pytest.raises(CheckpointError, match=message):
        load_policy_method(_edited(smoke_run, tmp_path, **change))


def test_a_policy_of_another_window_than_the_runs_is_refused(smoke_run, tmp_path):
    from dvs_rg.evaluation.evaluate import evaluate

    state = torch.load(smoke_run / "policy.pt", weights_only=True)
    state["config"]["env"]["sim"]["window_end"] = 3120
    path = tmp_path / "policy.pt"
    torch.save(state, path)
    with pytest.raises(CheckpointError, match="different scenarios") as exc:
        evaluate([smoke_run], [20001], tmp_path / "eval", policies=[path])
    # the field that differs is named, with both values, not two whole configs
    assert "window_end=3120 (not 3240)" in str(exc.value) and len(str(exc.value)) < 300


class _Payload:
    """Unpickling this runs ``touch MARKER`` (what a malicious shared policy would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def test_a_crafted_pickle_in_a_policy_file_is_refused_and_its_code_never_runs(tmp_path):
    from dvs_rg.evaluation.evaluate import main
    from dvs_rg.evaluation.methods import load_policy_method

    marker = tmp_path / "pwned"
    path = tmp_path / "policy.pt"
    config = {"env": {}, "model": {}, "algo": {"name": "ppo"}, "experiment": "rg", "seed": 0}
    torch.save({"format": FORMAT, "version": VERSION, "actor": {"w": _Payload(marker)}, "config": config,
                "fingerprint": fingerprint(SimConfig())}, path)  # fmt: skip
    assert not marker.exists()
    with pytest.raises(CheckpointError, match="refused: it holds objects other than tensors"):
        load_policy(path)
    with pytest.raises(CheckpointError, match="refused"):
        load_policy_method(path)
    with pytest.raises(SystemExit):
        main(["--policy", str(path), "--seeds", "20001", "--out", str(tmp_path / "eval")])
    assert not marker.exists()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"fingerprint": None}, "key 'fingerprint' is missing"),
        (
            {"config": {"env": {}, "model": {}, "algo": {}, "experiment": "rg", "seed": 0}},
            "'config.algo.name' is missing",
        ),
        ({"actor": {"w": [1.0]}}, "key 'actor.w' is a list, not a Tensor"),
        ({"format": "dvs-rg-checkpoint"}, "not a dvs-rg policy file .*a training checkpoint"),
        ({"version": 7}, "policy version 7; this dvs-rg reads 1"),
    ],
)
def test_a_foreign_or_incomplete_policy_file_is_named(tmp_path, change, message):
    config = {"env": {}, "model": {}, "algo": {"name": "ppo"}, "experiment": "rg", "seed": 0}
    state = {"format": FORMAT, "version": VERSION, "actor": {}, "config": config,
             "fingerprint": fingerprint(SimConfig())}  # fmt: skip
    state.update(change)
    state = {k: v for k, v in state.items() if v is not None}
    torch.save(state, tmp_path / "policy.pt")
    with pytest.raises(CheckpointError, match=message):
        load_policy(tmp_path / "policy.pt")
    with pytest.raises(CheckpointError, match="no policy file there"):
        load_policy(tmp_path / "missing.pt")


def test_replay_of_the_smoke_policy_gives_the_evaluation_episode(smoke_run, capsys):
    from dvs_rg.evaluation.methods import load_policy_method
    from dvs_rg.evaluation.replay import main
    from dvs_rg.rollout.runner import run_episodes

    result = main([str(smoke_run / "policy.pt"), "--seed", "20001", "--no-progress"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("replay rg_seed0 (rg) on scenario 'merge', demand seed 20001: 3000-3240 s")
    assert [line.split(" s ")[0] for line in lines[1:9]] == [f"{t}-{t + 30}" for t in range(3000, 3240, 30)]
    assert lines[9].startswith("episode: tts_system")
    _, _, actor, env_cfg = load_policy_method(smoke_run / "policy.pt")
    row = run_episodes(actor, env_cfg, [20001])[0]
    assert result["metrics"] == pytest.approx({k: row[k] for k in result["metrics"]}, rel=1e-6)
