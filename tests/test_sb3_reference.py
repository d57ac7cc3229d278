"""The outside reference: Stable-Baselines3 trains, unchanged, on the Gymnasium env's preset
and system reward, and its rows pair with No-VSL on the same demand seeds."""

from __future__ import annotations

import json

from benchmarks import sb3_reference


def test_sb3_trains_on_the_preset_and_pairs_with_no_vsl(tmp_path):
    out = tmp_path / "sb3"
    argv = ["--algos", "ppo", "td3", "--seeds", "0", "--episodes", "2", "--window-end", "3120",
            "--test-seeds", "20001", "20002", "--out", str(out)]  # fmt: skip
    sb3_reference.main(argv)
    record = json.loads((out / "sb3.json").read_text())
    assert record["preset"] == "lanedrop_eidm" and set(record["train_wall_s"]) == {"sb3_ppo_seed0", "sb3_td3_seed0"}
    lines = (out / "episodes.csv").read_text().splitlines()
    assert len(lines) == 1 + 3 * 2  # No-VSL and two runs on two seeds
    assert "| sb3_ppo |" in (out / "paired.md").read_text()
    # an evaluation episode depends on its demand seed only, not on what ran before
    env = sb3_reference.make_env(0, window_end=3120)
    try:
        again = sb3_reference.episode(env, None, 20002)
        first = sb3_reference.episode(env, None, 20001)
    finally:
        env.close()
    rows = {r["seed"]: r for r in json.loads((out / "no_vsl_rows.json").read_text())}
    assert rows[20001]["tts_system"] == first["tts_system"] and rows[20002]["trips"] == again["trips"]
    assert first != again
    # a rerun skips the finished runs
    model = out / "sb3_ppo_seed0" / "model.zip"
    stamp = model.stat().st_mtime_ns
    sb3_reference.main(argv)
    assert model.stat().st_mtime_ns == stamp
