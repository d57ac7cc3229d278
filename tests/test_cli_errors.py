"""Bad input at the command line is one clear message naming the value, never a traceback,
and it leaves no folder behind (each command runs as a user types it, in a subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch
from torchrl.data import Bounded

from dvs_rg.algorithms.baselines import fixed_limits_policy
from dvs_rg.config.schemas import TrainConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.training.checkpoint import CheckpointError, load_checkpoint

ROOT = Path(__file__).resolve().parents[1]


def _command(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """``python -m ARGS`` from an empty folder, so that any folder it makes shows there."""
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def _refused(proc: subprocess.CompletedProcess, message: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-3000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert message in proc.stderr, proc.stderr[-3000:]


@pytest.mark.parametrize(
    "override, message",
    [
        ("env.sim.v_min=50", "error: env.sim.v_min=50.0 is not allowed: a speed below v_max=30.76"),
        ("algo.iterations=0", "error: algo.iterations=0 is not allowed: a number >= 1"),
        ("seed=-1", "error: seed=-1 is not allowed: a whole number in [0, 2**31)"),
        ("env.num_workers=200", "error: env.num_workers=200 is not allowed: at most"),
        ("out_dir={tmp}/config.json", "error: out_dir='{tmp}/config.json' is not allowed: it is a file, not a folder"),
        ("hydra.run.dir={tmp}/config.json/run",
         "error: hydra.run.dir='{tmp}/config.json/run' is not allowed: {tmp}/config.json is a file, not a folder"),
        ("resume={tmp}/nowhere", "error: resume='{tmp}/nowhere': no checkpoint there"),
        ("resume={tmp}/config.json",
         "error: resume={tmp}/config.json is not a checkpoint: not a file that torch.save wrote"),
    ],
)  # fmt: skip
def test_bad_training_input_is_one_line_and_leaves_no_folder(tmp_path, override, message):
    (tmp_path / "config.json").write_text(json.dumps({"experiment": "rg"}))
    proc = _command(tmp_path, "dvs_rg.train", "+experiment=rg", "smoke=true", override.format(tmp=tmp_path))
    _refused(proc, message.format(tmp=tmp_path))
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert list((tmp_path / "cwd").iterdir()) == []  # no outputs/rg/seed-1/<time>/


@pytest.mark.parametrize(
    "override, message",
    [("algo.iterations=0", "algo.iterations=0 is not allowed"), ("resume=nowhere", "no checkpoint there")],
)
def test_a_bad_training_value_is_refused_before_torch_and_sumo_load(tmp_path, override, message):
    """``python -m dvs_rg.train`` composes and checks its config, and finds a resume's
    checkpoint, before the run's modules (torch, torchrl, libsumo) load: a bad value costs
    about a second, not the imports."""
    script = tmp_path / "refuse.py"
    script.write_text(
        "import runpy, sys\n"
        f"sys.argv = ['dvs_rg.train', '+experiment=rg', {override!r}]\n"
        "try:\n"
        "    runpy.run_module('dvs_rg.train', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as exc:\n"
        "    print(exc.code, sorted(m for m in ('torch', 'torchrl', 'libsumo') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert message in proc.stderr, proc.stderr[-3000:]
    assert proc.stdout.split() == ["2", "[]"], (proc.stdout, proc.stderr[-3000:])


def test_a_bad_seed_is_refused_by_the_config():
    with pytest.raises(ConfigError, match=r"seed=-1 is not allowed"):
        TrainConfig(seed=-1, out_dir="")


@pytest.mark.parametrize(
    "args, message",
    [
        (["--seeds", "-1"], "error: --seeds -1 is not allowed: demand seeds in [0, 2**31)"),
        (["--seeds", "20001", "--fixed", "20,20,20"],
         "error: --fixed 20,20,20 is not allowed: 5 speeds, one per controlled lane (3 given)"),
        (["--seeds", "20001", "--fixed", "5,20,20,20,20"],
         "error: --fixed 5,20,20,20,20 is not allowed: speeds in [12.88, 30.76] m/s"),
    ],
)  # fmt: skip
def test_bad_evaluation_numbers_are_named_before_sumo_starts(tmp_path, args, message):
    proc = _command(tmp_path, "dvs_rg.evaluate", "--out", str(tmp_path / "eval"), *args)
    _refused(proc, message)
    assert not (tmp_path / "eval").exists()


def test_an_evaluation_out_that_is_a_file_is_named_before_sumo_starts(tmp_path):
    (tmp_path / "taken").write_text("")
    proc = _command(tmp_path, "dvs_rg.evaluate", "--out", str(tmp_path / "taken"), "--seeds", "20001")
    _refused(proc, f"error: --out='{tmp_path / 'taken'}' is not allowed: it is a file, not a folder")


def _fake_run(folder: Path, config: dict | None) -> Path:
    folder.mkdir(parents=True)
    (folder / "history.json").write_text("[]")
    if config is not None:
        (folder / "config.json").write_text(json.dumps(config))
    return folder


def test_report_names_a_run_without_its_config_and_an_out_that_is_a_file(tmp_path):
    broken = _fake_run(tmp_path / "broken" / "run", None)
    proc = _command(tmp_path, "dvs_rg.report", str(broken.parent), "--out", str(tmp_path / "report"))
    _refused(
        proc, f"error: {broken / 'config.json'} is missing: a run folder holds history.json and config.json"
    )
    good = _fake_run(tmp_path / "good" / "run", {"experiment": "rg", "seed": 0})
    (tmp_path / "taken").write_text("")
    proc = _command(tmp_path, "dvs_rg.report", str(good.parent), "--out", str(tmp_path / "taken"))
    _refused(proc, f"error: --out='{tmp_path / 'taken'}' is not allowed: it is a file, not a folder")


def test_scenario_build_names_an_out_below_a_file(tmp_path):
    (tmp_path / "taken").write_text("")
    proc = _command(tmp_path, "dvs_rg.scenario", "build", "--out", str(tmp_path / "taken" / "merge"))
    _refused(proc, f"is not allowed: {tmp_path / 'taken'} is a file, not a folder")


def test_a_file_that_torch_did_not_write_is_named_as_such(tmp_path):
    path = tmp_path / "config.json"
    path.write_text("{}")
    with pytest.raises(
        CheckpointError, match="config.json is not a checkpoint: not a file that torch.save wrote"
    ):
        load_checkpoint(path)


def test_a_fixed_plan_at_the_bounds_is_posted_and_outside_them_is_named_as_typed():
    spec = Bounded(12.88, 30.76, shape=(5,), dtype=torch.float32)
    env = SimpleNamespace(full_action_spec_unbatched={"action": spec})
    fixed_limits_policy([12.88, 30.76, 20.0, 20.0, 20.0])(env)  # 12.88 is the float32 bound as typed
    with pytest.raises(ConfigError, match=r"speeds in \[12.88, 30.76\] m/s"):
        fixed_limits_policy([5.0, 20.0, 20.0, 20.0, 20.0])(env)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--seeds", "abc", "--out", "x"], "argument --seeds: invalid int value: 'abc'"),
        (["--jobs", "0", "--out", "x"], "--jobs=0 is not allowed: a number >= 1"),
        (["--episodes", "0", "--out", "x"], "--episodes=0 is not allowed"),
    ],
)
def test_evaluate_refuses_a_typo_before_torch_and_sumo_load(tmp_path, args, message):
    """A bad number is one line at once: the command line is read before the heavy imports
    (it took 8-24 s of imports before; issue 23). ``-X importtime`` shows what loaded."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "dvs_rg.evaluate", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 2 and message in proc.stderr
    imported = {line.split("|")[-1].strip() for line in proc.stderr.splitlines() if "import time:" in line}
    assert "torch" not in imported and "libsumo" not in imported and "torchrl" not in imported


@pytest.mark.parametrize(
    "module, args, message",
    [
        ("dvs_rg.train", ["+experiment=rgg"], "+experiment=rgg is not allowed: experiment is one of"),
        ("dvs_rg.train", ["scenario=lanedrp"], "scenario=lanedrp is not allowed: scenario is one of ['lanedrop'"),
        ("dvs_rg.headroom", ["paper", "--jobs", "x"], "argument --jobs: invalid int value: 'x'"),
        ("dvs_rg.headroom", ["lanedrp"], "scenario 'lanedrp' is not allowed: known presets are ['lanedrop'"),
        ("dvs_rg.replay", ["no_vsl", "--seed", "abc"], "argument --seed: invalid int value: 'abc'"),
        ("dvs_rg.replay", ["no_vsl", "--seed", "5", "--every", "0"], "--every=0 is not allowed"),
    ],
)
def test_train_headroom_and_replay_refuse_a_typo_before_torch_loads(tmp_path, module, args, message):
    """An unknown config-group option (train), preset (headroom) or a bad number is one line
    at once, before the heavy imports (``benchmarks/error_latency.py`` times them); train
    leaves no folder behind."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", module, *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr[-2000:]
    imported = {line.split("|")[-1].strip() for line in proc.stderr.splitlines() if "import time:" in line}
    assert "torch" not in imported and "torchrl" not in imported
    assert not list(cwd.iterdir())
