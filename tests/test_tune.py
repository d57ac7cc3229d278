"""The tuning study over Hydra's compose API: a real (smoke) study, resumed, and bad spaces."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dvs_rg.checkpoint import load_checkpoint
from dvs_rg.errors import ConfigError
from dvs_rg.tune import CONF, _compose, budget_overrides, default_values, load_space, study, trial_folder


def test_a_smoke_study_trains_each_trial_and_resumes_without_repeating(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}\n")
    overrides = ["+experiment=rg", "smoke=true", "env.sim.window_end=3060"]
    first = study(space, overrides, tmp_path / "study", trials=1, seed=0)
    assert first["trials"] == 1 and set(first["best"]) == {"algo.lr"}
    # the first trial is the config's own value, so the study can say whether it beats it
    assert first["best_is_defaults"] and first["defaults"] == default_values(overrides, load_space(space))
    folder = trial_folder(tmp_path / "study", first["best"])
    history = json.loads((folder / "history.json").read_text())
    assert first["best_value"] == max(r["eval"]["return"] for r in history if "eval" in r)
    # each finished trial's run is archived (small enough to commit with the study)
    assert load_checkpoint(folder / "checkpoint.pt", resume=True)["archived"]
    # asking for 2 keeps the first trial and trains one more
    second = study(space, overrides, tmp_path / "study", trials=2, seed=0)
    assert second["trials"] == 2
    assert len(list((tmp_path / "study" / "trials").iterdir())) == 2
    assert (tmp_path / "study" / "trials.csv").read_text().count("\n") == 3


@pytest.mark.parametrize(
    "text, match",
    [("algo.lr: {type: normal, low: 1, high: 2}\n", "algo.lr.type='normal'"),
     ("algo.lr: {type: float, low: 2, high: 1}\n", "low < high"),
     ("algo.epochs: {type: categorical, choices: []}\n", "choices")],
)  # fmt: skip
def test_a_bad_search_space_is_named(tmp_path, text, match):
    path = tmp_path / "space.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_space(path)
    with pytest.raises(ConfigError, match="does not exist"):
        load_space(tmp_path / "missing.yaml")


def test_an_episode_budget_is_the_same_for_every_trial():
    """--episodes fixes the training episodes and the number of validations, whatever a trial's
    episodes per iteration; a budget below one iteration per validation is named."""
    for per_worker, iterations in ((1, 90), (2, 45), (3, 30), (4, 22)):
        cfg = _compose(["+experiment=rg_congested", "out_dir=/tmp/x", f"algo.episodes_per_iteration={per_worker}"])
        got = budget_overrides(cfg, 180, 3)
        assert got == [f"algo.iterations={iterations}", f"logger.eval_every={iterations // 3}"]
    with pytest.raises(ConfigError, match="--episodes=10 gives 1 iterations"):
        budget_overrides(cfg, 10, 3)
    # a default outside the space is not enqueued (it would not be a trial of this space)
    assert default_values(["+experiment=rg_congested"], {"algo.lr": {"type": "float", "low": 0.1, "high": 1.0}}) is None


def test_the_shipped_space_loads():
    assert "algo.lr" in load_space(CONF / "tune" / "ppo.yaml")


SPACES = sorted((Path(__file__).resolve().parents[1] / "conf" / "tune").glob("*.yaml"))


@pytest.mark.parametrize("space_file", SPACES, ids=[p.stem for p in SPACES])
def test_every_shipped_space_composes_with_its_extremes(space_file):
    """Each key of a shipped space is a real setting: its lowest and highest values (first and
    last choices) compose with +experiment=rg_congested into a valid config."""
    from hydra import compose, initialize_config_dir

    from dvs_rg.config import register_configs, to_dataclass
    space = load_space(space_file)
    register_configs()
    conf = Path(__file__).resolve().parents[1] / "conf"
    for end in (0, -1):
        values = {k: (s["choices"][end] if s["type"] == "categorical" else (s["low"], s["high"])[end])
                  for k, s in space.items()}  # fmt: skip
        with initialize_config_dir(str(conf), version_base="1.3"):
            overrides = ["+experiment=rg_congested", "out_dir=/tmp/x", *(f"{k}={v}" for k, v in values.items())]
            cfg = compose("config", overrides)
        typed = to_dataclass(cfg)
        for key, value in values.items():
            group, name = key.split(".")
            got = getattr(getattr(typed, group), name)
            assert got == value if isinstance(value, str) else got == pytest.approx(value)


def test_the_study_finds_a_planted_optimum_far_from_the_defaults(tmp_path, monkeypatch):
    """The tuner is an instrument: with each trial's training replaced by a synthetic score
    whose optimum is planted at lr = 3e-2, two decades from the first trial (the defaults,
    lr 3e-4 under +experiment=rg), the study finds it within a factor of 2 and says the
    defaults were beaten."""
    import math

    import dvs_rg.tune as tune

    planted = 3e-2

    def score(overrides, values, folder, episodes=None, validations=3):
        return -((math.log10(values["algo.lr"]) - math.log10(planted)) ** 2)

    monkeypatch.setattr(tune, "train_and_score", score)
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-5, high: 1.0e-1, log: true}\n")
    result = study(space, ["+experiment=rg"], tmp_path / "study", trials=24, seed=0)
    assert result["defaults"] == {"algo.lr": pytest.approx(3e-4)} and not result["best_is_defaults"]
    assert abs(math.log10(result["best"]["algo.lr"] / planted)) < math.log10(2)
