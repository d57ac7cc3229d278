"""Hydra composition of every experiment; typos and wrong types fail at compose time."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

from dvs_rg.config import register_configs, to_dataclass
from dvs_rg.errors import ConfigError

CONF = str(Path(__file__).resolve().parents[1] / "conf")
EXPERIMENTS = {"rg": ("graph", False), "ppo": ("flat", False), "vs_ppo": ("flat", True)}


def _compose(overrides: list[str]):
    register_configs()
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("config", overrides=[*overrides, "out_dir=/tmp/unused"])


@pytest.mark.parametrize("experiment", sorted(EXPERIMENTS))
def test_every_experiment_composes(experiment):
    cfg = to_dataclass(_compose([f"+experiment={experiment}"]))
    state, shared = EXPERIMENTS[experiment]
    assert cfg.experiment == experiment
    assert cfg.model.state == state and cfg.env.shared_limit is shared
    assert cfg.env.sim.steps_per_episode == 80
    assert cfg.algo.iterations * cfg.algo.episodes_per_iteration * cfg.env.num_workers == 100


def test_a_typo_fails_at_compose_time_with_the_keys_name():
    with pytest.raises(ConfigCompositionException, match="lrr"):
        _compose(["+experiment=rg", "algo.lrr=0.1"])


def test_a_wrong_type_fails_at_compose_time():
    with pytest.raises((ConfigCompositionException, ValidationError), match="algo.epochs|epochs"):
        _compose(["+experiment=rg", "algo.epochs=many"])


def test_a_bad_simulation_value_names_the_key():
    cfg = _compose(["+experiment=rg", "env.sim.control_interval=7"])
    with pytest.raises(ConfigError, match="control_interval=7"):
        to_dataclass(cfg)


def test_an_unknown_experiment_is_refused():
    with pytest.raises(ConfigCompositionException, match="experiment"):
        _compose(["+experiment=dqn"])
