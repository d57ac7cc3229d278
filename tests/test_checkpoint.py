"""Checkpoints are loaded as tensors and plain data only: a crafted pickle is refused
before any of it runs, and a missing or mistyped key is named."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from dvs_rg.training.checkpoint import FORMAT, VERSION, CheckpointError, load_checkpoint, save_checkpoint

ROOT = Path(__file__).resolve().parents[1]
CONFIG = {"env": {}, "model": {}, "algo": {"name": "ppo"}, "experiment": "rg", "seed": 0}


class _Payload:
    """Unpickling this runs ``touch MARKER`` (what a malicious shared checkpoint would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def _crafted(tmp_path: Path) -> tuple[Path, Path]:
    marker = tmp_path / "pwned"
    path = tmp_path / "run" / "checkpoint.pt"
    path.parent.mkdir()
    state = {"format": FORMAT, "version": VERSION, "actor": {}, "iteration": 1, "frames": 0,
             "config": CONFIG, "learner": {"x": _Payload(marker)}, "history": []}  # fmt: skip
    torch.save(state, path)
    assert not marker.exists()
    return path, marker


def test_a_crafted_pickle_is_refused_and_its_code_never_runs(tmp_path):
    path, marker = _crafted(tmp_path)
    with pytest.raises(CheckpointError, match="refused: it holds objects other than tensors"):
        load_checkpoint(path)
    assert not marker.exists()


def test_resume_and_evaluate_refuse_a_crafted_pickle_without_running_it(tmp_path):
    path, marker = _crafted(tmp_path)
    cmd = [sys.executable, "-m", "dvs_rg.train", "+experiment=rg", "smoke=true", f"resume={path.parent}",
           f"hydra.run.dir={tmp_path / 'new'}"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "refused" in proc.stderr
    assert not marker.exists()
    from dvs_rg.evaluation.methods import load_run

    with pytest.raises(CheckpointError, match="refused"):
        load_run(path.parent)
    assert not marker.exists()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"iteration": None}, "key 'iteration' is missing"),
        ({"iteration": "3"}, "key 'iteration' is a str, not a int"),
        ({"config": {**CONFIG, "seed": None}}, "key 'config.seed' is missing"),
        ({"actor": [1, 2]}, "key 'actor' is a list, not a dict"),
    ],
)
def test_a_missing_or_mistyped_key_is_named(tmp_path, change, message):
    state = {"actor": {}, "iteration": 3, "frames": 0, "config": CONFIG}
    for key, value in change.items():
        if value is None:
            state.pop(key)
        else:
            state[key] = value
    for key, value in list(state.get("config", {}).items()):
        if value is None:
            state["config"] = {k: v for k, v in state["config"].items() if k != key}
    path = save_checkpoint(tmp_path / "checkpoint.pt", state)
    with pytest.raises(CheckpointError, match=message):
        load_checkpoint(path)


def test_resuming_needs_the_learners_state(tmp_path):
    path = save_checkpoint(tmp_path / "best.pt", {"actor": {}, "iteration": 3, "frames": 0, "config": CONFIG})
    assert load_checkpoint(path)["iteration"] == 3  # enough to evaluate
    with pytest.raises(CheckpointError, match="key 'learner' is missing"):
        load_checkpoint(path, resume=True)


@pytest.mark.parametrize("size", [200, 5_000, 30_000, 50_000])
def test_a_truncated_policy_file_is_named_at_every_cut(tmp_path, size):
    """A policy file cut anywhere (a copy stopped early) is one error naming the file, from
    the loader that evaluate, replay and train resume= share."""
    from dvs_rg.training.policy import load_policy

    whole = (ROOT / "policies" / "lanedrop_eidm" / "td3_seed0.pt").read_bytes()
    assert len(whole) > size
    cut = tmp_path / "cut.pt"
    cut.write_bytes(whole[:size])
    with pytest.raises(CheckpointError, match=f"{cut} is not a readable policy file .truncated or corrupt."):
        load_policy(cut)
    with pytest.raises(CheckpointError, match=f"{cut} is not a readable checkpoint"):
        load_checkpoint(cut)
