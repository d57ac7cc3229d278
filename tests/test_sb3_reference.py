"""The outside reference: Stable-Baselines3 trains, unchanged, on the Gymnasium env's preset
and system reward, and its rows pair with No-VSL on the same demand seeds."""

from __future__ import annotations

import json
import tempfile

import numpy as np
import pytest

from benchmarks import sb3_reference


def test_sb3_trains_on_the_preset_and_pairs_with_no_vsl(tmp_path, monkeypatch):
    out = tmp_path / "sb3"
    scratch = tmp_path / "tempdir"  # SB3's default logger would leave an SB3-<time> folder here per learn
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    argv = ["--algos", "ppo", "td3", "--seeds", "0", "--episodes", "2", "--window-end", "3120",
            "--test-seeds", "20001", "20002", "--out", str(out)]  # fmt: skip
    sb3_reference.main(argv)
    record = json.loads((out / "sb3.json").read_text())
    assert record["preset"] == "lanedrop_eidm" and set(record["train_wall_s"]) == {"sb3_ppo_seed0", "sb3_td3_seed0"}
    lines = (out / "episodes.csv").read_text().splitlines()
    assert len(lines) == 1 + 3 * 2  # No-VSL and two runs on two seeds
    assert "| sb3_ppo |" in (out / "paired.md").read_text()
    assert not list(scratch.glob("SB3-*")), "training left SB3's log folders in the temp dir"
    # what each final policy posts, replayed from its model.zip on the first test seed
    limits = (out / "limits.md").read_text()
    assert "test seed 20001" in limits and "| sb3_ppo_seed0 | " in limits and "| sb3_td3_seed0 | " in limits
    posted = json.loads((out / "sb3_ppo_seed0" / "limits.json").read_text())
    low, high = posted["box"]
    assert np.array(posted["limits"]).ndim == 2 and low <= np.min(posted["limits"]) <= np.max(posted["limits"]) <= high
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
    # limits.json names the model.zip it was replayed from; one of another model is replayed again
    cache = out / "sb3_ppo_seed0" / "limits.json"
    stale = {**posted, "model": "0" * 16, "limits": np.zeros_like(posted["limits"]).tolist()}
    cache.write_text(json.dumps(stale))
    sb3_reference.main(argv)
    assert json.loads(cache.read_text())["limits"] == posted["limits"]
    # PPO acts on [-1, 1]: its deterministic limits lie inside the box, not all at a bound
    # (on the box in m/s its Gaussian from mean 0 clipped every action to v_min)
    from stable_baselines3 import PPO

    policy = PPO.load(model, device="cpu")
    env = sb3_reference.make_env(0, window_end=3120, rescaled=True)
    try:
        obs, _ = env.reset(options={"demand_seed": 20001})
        limits = env.action(policy.predict(obs, deterministic=True)[0])
        low, high = env.unwrapped.action_space.low, env.unwrapped.action_space.high
    finally:
        env.close()
    assert np.all(limits > low + 1.0) and np.all(limits < high - 1.0), limits
    # rows of the earlier action path (no action space named) are refused, not reused
    rows_file = out / "sb3_ppo_seed0" / "rows.json"
    saved = json.loads(rows_file.read_text())
    assert saved["action_space"] == "[-1, 1]"
    rows_file.write_text(json.dumps({k: v for k, v in saved.items() if k != "action_space"}))
    with pytest.raises(SystemExit, match="acted on the action space 'box', not '\\[-1, 1\\]'"):
        sb3_reference.main(argv)


def test_chunked_training_gives_one_learns_weights_and_a_stopped_run_goes_on(tmp_path):
    """Checkpoints every 2 episodes leave PPO's weights those of one uninterrupted learn; a
    run asked for more episodes than its checkpoint holds goes on from it, TD3 with its
    replay buffer (its transitions are those of every episode, not of the new ones only)."""
    import torch

    for algo in ("ppo", "td3"):
        whole_env = sb3_reference.make_env(0, window_end=3120)
        steps = whole_env.unwrapped.config.steps_per_episode
        try:
            whole = sb3_reference.build(algo, whole_env, 0, steps)
            whole.learn(total_timesteps=4 * steps)
        finally:
            whole_env.close()
        env = sb3_reference.make_env(0, window_end=3120)
        try:
            chunked, progress = sb3_reference.train(algo, env, 0, 4, tmp_path / f"{algo}_chunked", chunk=2)
        finally:
            env.close()
        assert progress["episodes"] == 4 and progress["resumed_at"] == []
        pairs = zip(whole.policy.state_dict().items(), chunked.policy.state_dict().values(), strict=True)
        assert all(torch.equal(a, b) for (_, a), b in pairs), algo
    folder = tmp_path / "td3"
    for episodes in (2, 4):  # the second call finds the first's checkpoint
        env = sb3_reference.make_env(0, window_end=3120)
        try:
            model, progress = sb3_reference.train("td3", env, 0, episodes, folder, chunk=2)
        finally:
            env.close()
    assert progress["episodes"] == 4 and progress["resumed_at"] == [2]
    assert model.replay_buffer.size() == 4 * steps
    assert json.loads((folder / "progress.json").read_text()) == progress
    assert sorted(p.name for p in folder.iterdir()) == ["checkpoint.zip", "progress.json", "replay_buffer.pkl"]


def test_runs_pair_with_the_study_references_only_on_the_same_no_vsl_episodes(tmp_path):
    """A planted constant plan 2 veh·h behind one run (and 1 ahead of the other) is found
    exactly against the study's float32 No-VSL rows; a study with one No-VSL episode changed
    is refused with its seed named, and a missing one is said to be missing."""
    seeds = [20001, 20002, 20003]
    ours = [{"method": "no_vsl", "run": "no_vsl", "seed": s, "tts_system": 100.0 + s / 7} for s in seeds]
    for run, shift in (("sb3_ppo_seed0", -5.0), ("sb3_ppo_seed1", -1.0)):
        ours += [{"method": "sb3_ppo", "run": run, "seed": s, "tts_system": 100.0 + s / 7 + shift + s % 2}
                 for s in seeds]  # fmt: skip
    study = [{**r, "tts_system": float(np.float32(r["tts_system"]))} for r in ours if r["method"] == "no_vsl"]
    study += [{"method": "constant", "seed": s, "tts_system": 100.0 + s / 7 - 3.0 + s % 2} for s in seeds]
    study += [{"method": "dvs_rg", "seed": s, "tts_system": 0.0} for s in seeds]  # not a reference
    others = dict.fromkeys(sb3_reference.METRICS[1:], 0.0)
    ours, study = [{**others, **r} for r in ours], [{**others, **r} for r in study]
    path = tmp_path / "summary.json"
    path.write_text(json.dumps({"rows": study, "commit": "abc1234def"}))
    refs, source = sb3_reference.study_references(ours, path)
    assert {r["method"] for r in refs} == {"constant"} and "abc1234" in source
    text = sb3_reference.references_markdown(ours, refs, source)
    assert "| method − constant |" in text
    assert "| sb3_ppo_seed0 | 3 | -2.00 [-2.00, -2.00]" in text and "| sb3_ppo_seed1 | 3 | +2.00 [+2.00, +2.00]" in text
    assert "| sb3_ppo | 3 | +0.00" in text
    study[1] = {**study[1], "tts_system": study[1]["tts_system"] + 0.01}
    path.write_text(json.dumps({"rows": study}))
    refs, source = sb3_reference.study_references(ours, path)
    assert refs == [] and "differ from these on test seeds [20002]" in source
    refs, source = sb3_reference.study_references(ours, tmp_path / "absent.json")
    assert refs == [] and "absent" in source and "No-VSL only" in source
