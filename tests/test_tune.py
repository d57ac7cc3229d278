"""The tuning study over Hydra's compose API: a real (smoke) study, resumed, and bad spaces."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dvs_rg.core.errors import ConfigError
from dvs_rg.studies.tune import (
    CONF,
    _compose,
    budget_overrides,
    default_values,
    load_space,
    study,
    trial_folder,
)
from dvs_rg.training.checkpoint import load_checkpoint


def test_a_smoke_study_trains_each_trial_and_resumes_without_repeating(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}\n")
    overrides = ["+experiment=rg", "smoke=true", "env.sim.window_end=3060", "env.num_workers=1"]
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

    from dvs_rg.config.schemas import register_configs, to_dataclass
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

    import dvs_rg.studies.tune as tune

    planted = 3e-2

    def score(overrides, values, folder, episodes=None, validations=3):
        return -((math.log10(values["algo.lr"]) - math.log10(planted)) ** 2)

    monkeypatch.setattr(tune, "train_and_score", score)
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-5, high: 1.0e-1, log: true}\n")
    result = study(space, ["+experiment=rg"], tmp_path / "study", trials=24, seed=0)
    assert result["defaults"] == {"algo.lr": pytest.approx(3e-4)} and not result["best_is_defaults"]
    assert abs(math.log10(result["best"]["algo.lr"] / planted)) < math.log10(2)


def test_with_training_seeds_the_study_avoids_values_that_fail_on_a_seed(tmp_path, monkeypatch):
    """A planted case of issue 20's confirmation: above lr 1e-2 the learner fails on training
    seed 1 and wins on seed 0, whose optimum is 3e-2. Scored on seed 0 alone the study picks
    the failing values; scored on seeds 0 and 1 it must land below 1e-2, both far from the
    defaults (3e-4), and each trial holds both seeds' scores and runs."""
    import math

    import dvs_rg.studies.tune as tune

    def score(overrides, values, folder, episodes=None, validations=3):
        seed = next((int(o.split("=")[1]) for o in overrides if o.startswith("seed=")), 0)
        folder.mkdir(parents=True)
        lr = values["algo.lr"]
        return -((math.log10(lr) - math.log10(3e-2)) ** 2) - (10.0 if seed == 1 and lr > 1e-2 else 0.0)

    monkeypatch.setattr(tune, "train_and_score", score)
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-5, high: 1.0e-1, log: true}\n")
    one = study(space, ["+experiment=rg"], tmp_path / "one", trials=24, seed=0)
    assert one["best"]["algo.lr"] > 1e-2 and one["training_seeds"] is None
    two = study(space, ["+experiment=rg"], tmp_path / "two", trials=24, seed=0, training_seeds=(0, 1))
    assert 3e-3 < two["best"]["algo.lr"] <= 1e-2 and not two["best_is_defaults"]
    assert two["training_seeds"] == [0, 1] and set(two["best_scores"]) == {"0", "1"}
    assert two["best_value"] == pytest.approx(sum(two["best_scores"].values()) / 2)
    assert (tmp_path / "two" / "trials.csv").read_text().splitlines()[0].startswith("trial,value,seed0,seed1,")
    assert len(list((tmp_path / "two" / "trials").iterdir())) == 2 * 24
    with pytest.raises(ConfigError, match=r"started with \[0, 1\]"):
        study(space, ["+experiment=rg"], tmp_path / "two", trials=25, seed=0, training_seeds=(0, 2))


@pytest.mark.parametrize(
    "argv, said",
    [(["seed=1", "--training-seeds", "0", "1"], "seed= and --training-seeds both set the training seed"),
     (["--training-seeds", "0", "0"], "--training-seeds [0, 0] is not allowed: distinct whole numbers >= 0"),
     (["--training-seeds", "-1"], "--training-seeds [-1] is not allowed")],
)  # fmt: skip
def test_bad_training_seeds_are_named_before_any_trial(tmp_path, capsys, argv, said):
    from dvs_rg.studies.tune import main

    with pytest.raises(SystemExit) as exc:
        overrides = [a for a in argv if "=" in a]
        main([str(CONF / "tune" / "ppo.yaml"), "+experiment=rg", *overrides, "--out", str(tmp_path / "study"),
              *(a for a in argv if a not in overrides)])  # fmt: skip
    assert exc.value.code == 2 and said in capsys.readouterr().err
    assert not (tmp_path / "study").exists()


def test_a_study_stopped_in_its_first_trial_has_its_provenance_record(tmp_path, monkeypatch):
    """A long study is committed mid-way (its runs resume from the repository), and every
    results folder needs its record (tests/test_provenance.py), before any trial finishes too."""
    import dvs_rg.studies.tune as tune
    from dvs_rg.core import provenance

    def stopped(overrides, values, folder, episodes=None, validations=3):
        raise KeyboardInterrupt

    monkeypatch.setattr(tune, "train_and_score", stopped)
    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-5, high: 1.0e-1, log: true}\n")
    with pytest.raises(KeyboardInterrupt):
        study(space, ["+experiment=rg"], tmp_path / "study", trials=2, seed=0, training_seeds=(0, 1))
    record = provenance.read(tmp_path / "study")
    validation = list(_compose(["+experiment=rg", "out_dir=/tmp/x"]).env.eval_demand_seeds)
    assert record["trials"] == 0 and record["trials_planned"] == 2 and list(record["seeds"]) == validation


def test_a_killed_study_closes_its_workers_keeps_its_trial_and_says_so(tmp_path):
    """``kill PID`` stops a study as it stops a training run (``dvs_rg.core.stopping``, whose
    Ctrl-C ``test_resume_safety`` checks): the running trial's workers are closed (a killed
    study's used to stay, idle), its checkpoint stays for the rerun, and one line says so."""
    import signal
    import sys

    from tests.drills import stop_after_checkpoint
    from tests.test_resume_safety import LONG_TINY_RUN, ROOT

    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}\n")
    out = tmp_path / "study"
    tiny = [o for o in LONG_TINY_RUN if not o.startswith("logger.progress=")] + ["env.num_workers=1"]
    cmd = [sys.executable, "-m", "dvs_rg.tune", str(space), "+experiment=rg", *tiny, "--out", str(out), "--trials", "1"]
    code, err = stop_after_checkpoint(cmd, ROOT, out / "trials", "sigterm")
    assert code == 128 + signal.SIGTERM, err[-2000:]
    assert "Traceback" not in err and f"stopped by SIGTERM: {out} keeps" in err, err[-2000:]
    [checkpoint] = (out / "trials").rglob("checkpoint.pt")
    assert 1 <= load_checkpoint(checkpoint, resume=True)["iteration"] < 200
    import optuna

    [trial] = optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}").trials
    assert trial.state == optuna.trial.TrialState.RUNNING  # the rerun retries its values, resuming its run


def test_a_first_trial_stopped_and_retried_is_still_the_defaults(tmp_path, monkeypatch):
    """The first trial is the config's own values; a study stopped in it retries those values
    on resume, and the retry is still marked as the defaults (it once lost the mark, so that
    best.json could not say whether the best beats them)."""
    import optuna

    import dvs_rg.studies.tune as tune

    space = tmp_path / "space.yaml"
    space.write_text("algo.lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}\n")
    overrides = ["+experiment=rg"]
    out = tmp_path / "study"

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(tune, "score_trial", stopped)
    with pytest.raises(KeyboardInterrupt):
        study(space, overrides, out, trials=1, seed=0)
    monkeypatch.setattr(tune, "score_trial", lambda overrides, values, *a: (-values["algo.lr"], {}))
    result = study(space, overrides, out, trials=2, seed=0)
    assert result["defaults"] == default_values(overrides, load_space(space)) and result["defaults_value"] is not None
    trials = optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}").trials
    retried = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE and t.params == result["defaults"]]
    assert len(retried) == 1 and retried[0].user_attrs["defaults"]
    csv_rows = (out / "trials.csv").read_text().splitlines()[1:]
    assert sorted(row.split(",")[2] for row in csv_rows) == ["False", "True"]
