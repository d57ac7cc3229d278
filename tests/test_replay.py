"""Replay: one episode, a line per control interval, through evaluation's env and action
path; sumo-gui under Xvfb writes PNG frames and a GIF; bad input is one error line."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dvs_rg.config.schemas import EnvConfig, TrainConfig, algo_config
from dvs_rg.evaluation.methods import rule_policy
from dvs_rg.rollout.runner import run_episodes
from dvs_rg.training.policy import fingerprint, save_policy
from tests.conftest import SHORT

ROOT = Path(__file__).resolve().parents[1]
SEED = 20001


@pytest.fixture(scope="module")
def no_control() -> dict:
    """The evaluation episode of no control on the short window."""
    return run_episodes(None, EnvConfig(sim=SHORT), [SEED])[0]


def _lines(out: str) -> list[str]:
    return [line for line in out.splitlines() if line.strip()]


def test_replay_of_no_control_prints_each_interval_and_the_episodes_metrics(no_control, capsys):
    from dvs_rg.evaluation.replay import main

    result = main(["no_vsl", "--seed", str(SEED), "--window-end", "3120", "--no-progress"])
    lines = _lines(capsys.readouterr().out)
    assert lines[0].startswith(f"replay no_vsl (no_vsl) on scenario 'merge', demand seed {SEED}: 3000-3120 s")
    intervals = lines[1:5]
    assert [line.split(" s ")[0] for line in intervals] == [
        "3000-3030",
        "3030-3060",
        "3060-3090",
        "3090-3120",
    ]
    for line in intervals:
        assert "limits (m/s) m5_0=30.76 m5_1=30.76 m5_2=30.76 m5_3=30.76 m5_4=30.76" in line
        for key in ("reward", "tts_system", "tst", "npc"):
            assert f"  {key} " in line
    assert lines[5].startswith("episode: tts_system") and "return" in lines[5]
    assert lines[6] == "limits over the episode (min-max m/s): " + "  ".join(f"m5_{i}=30.76-30.76" for i in range(5))
    assert len(lines) == 7
    assert [row["limits"] for row in result["rows"]] == [[30.76] * 5] * 4
    # the evaluation episode, number for number
    assert result["metrics"] == pytest.approx({k: no_control[k] for k in result["metrics"]}, rel=1e-6)
    assert result["rows"][-1]["tts_system"] == pytest.approx(no_control["tts_system"])


def test_replay_of_a_shared_rule_policy_file(tmp_path, capsys):
    """A policy.pt of a controller that does not learn: its config rebuilds DVS-Rule."""
    from dvs_rg.evaluation.replay import main

    cfg = TrainConfig(algo=algo_config("rule"), experiment="rule", out_dir=str(tmp_path))
    raw = dataclasses.asdict(dataclasses.replace(cfg, env=EnvConfig(sim=SHORT)))
    path = save_policy(tmp_path / "policy.pt", {}, raw, fingerprint(SHORT))
    result = main([str(path), "--seed", str(SEED), "--no-progress"])
    lines = _lines(capsys.readouterr().out)
    assert lines[0].startswith("replay rule_seed0 (rule) on scenario 'merge'")
    assert len(result["rows"]) == 4 and len(lines) == 7  # the intervals, the episode, the limits' range
    rule = run_episodes(rule_policy, EnvConfig(sim=SHORT), [SEED])[0]
    assert result["metrics"] == pytest.approx({k: rule[k] for k in result["metrics"]}, rel=1e-6)


def test_snapshot_writes_png_frames_and_a_gif_of_the_same_episode(no_control, tmp_path, capsys):
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed: apt-get install xvfb")
    from PIL import Image

    from dvs_rg.evaluation.replay import main

    display = os.environ.get("DISPLAY")
    out = tmp_path / "frames"
    result = main(["no_vsl", "--seed", str(SEED), "--window-end", "3120", "--snapshot", str(out),
                   "--every", "2", "--no-progress"])  # fmt: skip
    assert os.environ.get("DISPLAY") == display  # Xvfb's display is gone with it
    frames = sorted(out.glob("frame_*.png"))
    assert [p.name for p in frames] == ["frame_0000.png", "frame_0002.png", "frame_0004.png"]  # + the end
    for frame in frames:
        assert frame.stat().st_size > 2_000
        with Image.open(frame) as image:
            assert image.format == "PNG" and image.width > 600 and image.height > 300
            # the road (lanes coloured by their limit) is readable: rows mostly of saturated
            # colour make up its height, about 50 px zoomed on the controlled section (18 before)
            rgb = np.asarray(image.convert("RGB")).astype(int)
            road = ((rgb.max(axis=2) - rgb.min(axis=2)) > 100).mean(axis=1) > 0.5
            assert road.sum() >= 40, f"{frame.name}: the road is {road.sum()} px high"
    with Image.open(out / "replay.gif") as gif:
        assert gif.n_frames == len(frames)
    assert f"wrote 3 frames to {out}" in capsys.readouterr().out
    assert json.loads((out / "provenance.json").read_text())["seeds"] == [SEED]
    # sumo-gui driven through TraCI simulates the very episode libsumo does
    assert result["metrics"] == pytest.approx({k: no_control[k] for k in result["metrics"]}, rel=1e-6)


def test_snapshot_without_xvfb_says_what_to_install(monkeypatch, tmp_path):
    from dvs_rg.evaluation import gui, replay
    monkeypatch.setattr(gui.shutil, "which", lambda name: None)
    with pytest.raises(replay.ReplayError, match=r"Xvfb is not installed: apt-get install xvfb"):
        replay.replay(replay.resolve("no_vsl"), SEED, 3120, snapshot=tmp_path / "frames")


def test_gui_without_a_display_says_so(monkeypatch):
    from dvs_rg.evaluation import replay

    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(replay.ReplayError, match="--gui needs a display"):
        replay.replay(replay.resolve("no_vsl"), SEED, 3120, gui=True)


def test_an_unknown_policy_or_run_is_one_error_line_without_a_traceback(tmp_path):
    cmd = [sys.executable, "-m", "dvs_rg.replay", str(tmp_path / "nowhere"), "--seed", "1"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert errors == [
        f"python -m dvs_rg.replay: error: POLICY_OR_RUN '{tmp_path / 'nowhere'}' is neither a policy file, "
        "a run folder nor one of no_vsl, rule, mtfc, mtfc_uniform, mtfc_lanes, switch"
    ]


@pytest.mark.parametrize(
    "args, message",
    [
        (["no_vsl", "--seed", "-1"], "--seed=-1 is not allowed: a demand seed in [0, 2**31)"),
        (["no_vsl", "--seed", "x"], "argument --seed: invalid int value: 'x'"),
        (
            ["no_vsl", "--seed", "1", "--window-end", "3100"],
            "--window-end=3100: control_interval=30 is not allowed",
        ),
        (["no_vsl", "--seed", "1", "--every", "0"], "--every=0 is not allowed"),
        (["{empty}", "--seed", "1"], "is a folder without policy.pt, best.pt or checkpoint.pt"),
    ],
)
def test_bad_arguments_are_one_error_line(args, message, tmp_path, capsys):
    from dvs_rg.evaluation.replay import main

    args = [a.replace("{empty}", str(tmp_path)) for a in args]
    with pytest.raises(SystemExit) as info:
        main(args)
    assert info.value.code == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(errors) == 1 and message in errors[0]


def test_replay_under_a_fault_profile_is_evaluations_episode_under_it(monkeypatch, capsys):
    """--faults PROFILE replays the episode that evaluate --faults PROFILE runs on the seed:
    the profile's fault transform on the readings, seeded by the demand seed as evaluation
    seeds it, and the same metrics."""
    from dvs_rg.envs.faults import LaneSensorFaults
    from dvs_rg.evaluation import replay as replay_module
    from dvs_rg.evaluation.evaluate import fault_profile
    from dvs_rg.rollout.runner import fault_seed, seed_faults

    seen = []

    def spy(env, faults, seed):
        seed_faults(env, faults, seed)
        seen.extend((t.rate, t.generator.initial_seed()) for t in env.transform if isinstance(t, LaneSensorFaults))

    monkeypatch.setattr(replay_module, "seed_faults", spy)
    profile = fault_profile("dropout30")
    args = ["rule", "--seed", str(SEED), "--window-end", "3120", "--faults", "dropout30", "--no-progress"]
    result = replay_module.main(args)
    assert "sensor faults dropout at rate 0.3" in _lines(capsys.readouterr().out)[0]
    assert seen == [(pytest.approx(0.3), fault_seed(0, SEED))]
    rule = run_episodes(rule_policy, EnvConfig(sim=SHORT), [SEED], faults=profile)[0]
    assert result["metrics"] == pytest.approx({k: rule[k] for k in result["metrics"]}, rel=1e-6)


def test_an_unknown_fault_profile_is_one_error_line(capsys):
    from dvs_rg.evaluation.replay import main

    with pytest.raises(SystemExit):
        main(["no_vsl", "--seed", "1", "--faults", "nosuch"])
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(errors) == 1 and "nosuch" in errors[0] and "dropout30" in errors[0]
