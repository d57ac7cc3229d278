"""Hydra composition of every experiment; typos and wrong types fail at compose time."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

from dvs_rg.algorithms.mtfc import MtfcSchema
from dvs_rg.algorithms.rule import RuleConfig, RuleSchema
from dvs_rg.config import controllers
from dvs_rg.config.schemas import (
    AlgoConfig,
    ControllerConfig,
    OffPolicyConfig,
    PPOConfig,
    TrainConfig,
    algo_config,
    register_configs,
    to_dataclass,
)
from dvs_rg.core.errors import ConfigError

CONF = str(Path(__file__).resolve().parents[1] / "conf")
EXPERIMENTS = {
    "rg": ("graph", False, "ppo"),
    "ppo": ("flat", False, "ppo"),
    "vs_ppo": ("flat", True, "ppo"),
    "td3": ("flat", False, "td3"),
    "ddpg": ("flat", False, "ddpg"),
    "td3lvsl": ("density", False, "td3"),
    "no_vsl": (None, False, "no_vsl"),
    "rule": (None, False, "rule"),
    "mtfc": (None, False, "mtfc"),
    "mtfc_lanes": (None, False, "mtfc"),
    "mtfc_lanedrop": (None, False, "mtfc"),
    "switch": (None, False, "switch"),
    "rg_congested": ("graph", False, "ppo"),
    "rg_signal": ("graph", False, "ppo"),
    "ppo_congested": ("flat", False, "ppo"),
    "td3_congested": ("flat", False, "td3"),
    "rg_feedback": ("graph", False, "ppo"),
    "ppo_feedback": ("flat", False, "ppo"),
    "td3_feedback": ("flat", False, "td3"),
    "rg_feedback_plan": ("graph", False, "ppo"),
    "rg_congested_plan": ("graph", False, "ppo"),
    "ppo_congested_plan": ("flat", False, "ppo"),
}


def test_every_experiment_file_is_listed():
    files = {p.stem for p in (Path(CONF) / "experiment").glob("*.yaml")}
    assert files == set(EXPERIMENTS)


def test_the_tuned_mtfc_runs_on_the_lane_drop():
    cfg = to_dataclass(_compose(["+experiment=mtfc_lanedrop"]))
    assert cfg.env.sim.scenario == "lanedrop" and cfg.algo.variant == "lanes"
    assert cfg.algo.occupancy_target == pytest.approx(0.1417)
    assert type(cfg.algo) is MtfcSchema  # MTFC's own schema: its settings under algo


def test_a_controller_has_its_settings_under_algo_and_refuses_anothers():
    cfg = to_dataclass(_compose(["+experiment=rule", "algo.occupancy_high=0.3"]))
    assert type(cfg.algo) is RuleSchema and cfg.algo.occupancy_high == 0.3
    assert controllers.settings("rule", cfg.algo) == RuleConfig(occupancy_high=0.3)
    with pytest.raises(ConfigCompositionException, match="k_p"):
        _compose(["+experiment=rule", "algo.k_p=1.5"])  # MTFC's gain
    with pytest.raises(ConfigError, match="occupancy_mid"):
        to_dataclass(_compose(["+experiment=rule", "algo.occupancy_mid=0.5"]))  # above occupancy_high


def _compose(overrides: list[str]):
    register_configs()
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("config", overrides=[*overrides, "out_dir=/tmp/unused"])


@pytest.mark.parametrize("experiment", sorted(EXPERIMENTS))
def test_every_experiment_composes(experiment):
    cfg = to_dataclass(_compose([f"+experiment={experiment}"]))
    state, shared, algo = EXPERIMENTS[experiment]
    assert cfg.experiment == experiment and cfg.algo.name == algo
    assert cfg.env.shared_limit is shared
    feedback = "_feedback" in experiment  # the 3-hour window of lanedrop_eidm_peak_wide
    assert cfg.env.sim.steps_per_episode == (360 if feedback else 80)
    if state is not None:  # a learner: the paper's budget of 100 training episodes
        assert cfg.model.state == state
        # but DVS-RG on the congested preset: 300, whose antithetic pairs need more episodes
        # (issue 20), and 400 where feedback pays (issue 35's budget)
        congested = ("rg_congested", "ppo_congested", "rg_signal", "rg_congested_plan", "ppo_congested_plan")
        budget = 300 if experiment in congested else 400 if feedback else 100
        assert cfg.algo.iterations * cfg.algo.episodes_per_iteration * cfg.env.num_workers == budget


@pytest.mark.parametrize("experiment", ["td3_congested", "td3_feedback"])
def test_a_td3_study_runs_exploration_noise_over_its_whole_run(experiment):
    """The noise anneals over the run's collected frames: with the 8000-frame default (100
    episodes of 80 steps), td3_feedback's 360-step episodes had it at its end by iteration 6."""
    cfg = to_dataclass(_compose([f"+experiment={experiment}"]))
    frames = cfg.algo.iterations * cfg.algo.episodes_per_iteration * cfg.env.num_workers * cfg.env.sim.steps_per_episode
    assert cfg.algo.exploration_anneal_frames == frames


def test_the_baselines_carry_their_papers_settings():
    ddpg = to_dataclass(_compose(["+experiment=ddpg"]))
    assert (ddpg.model.hidden, ddpg.model.critic_hidden, ddpg.model.activation, ddpg.model.squash) == (
        [60], [50], "relu", "sigmoid")  # fmt: skip
    assert (ddpg.algo.lr, ddpg.algo.critic_lr, ddpg.algo.gamma, ddpg.algo.tau) == (2e-4, 5e-4, 0.9, 0.01)
    assert ddpg.env.action_step == pytest.approx(2.2352)  # 5 mph
    lvsl = to_dataclass(_compose(["+experiment=td3lvsl"]))
    assert lvsl.env.sim.controlled_areas == ["MI", "DSA", "AA"]
    assert lvsl.env.reward.form == "hybrid" and lvsl.model.state == "density"


def test_fault_profiles_compose_into_the_env():
    cfg = to_dataclass(_compose(["+experiment=rg", "faults@env.faults=dropout30"]))
    assert (cfg.env.faults.kind, cfg.env.faults.rate) == ("dropout", 0.3)
    assert to_dataclass(_compose(["+experiment=rg"])).env.faults.kind is None


@pytest.mark.parametrize(
    "override, message",
    [
        ("algo.name=sac", "algo.name='sac'"),
        ("algo.gamma=1.5", "algo.gamma=1.5"),
        ("algo.minibatch_size=0", "algo.minibatch_size=0"),
        ("algo.name=td3", "algo.name='td3' is not allowed: one of ('ppo',) with this algo group"),
        ("model.state=grid", "model.state='grid'"),
        ("model.activation=gelu", "model.activation='gelu'"),
        ("env.action_step=50", "env.action_step=50"),
        ("env.reward.form=shaped", "env.reward.form='shaped'"),
        ("env.sim.controlled_areas=[DSA,XX]", "controlled_areas"),
        ("env.max_worker_restarts=-1", "env.max_worker_restarts=-1"),
        ("logger.eval_jobs=0", "logger.eval_jobs=0"),
        ("logger.eval_every=0", "logger.eval_every=0"),
    ],
)
def test_bad_values_name_the_key_and_what_is_allowed(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        to_dataclass(_compose(["+experiment=rg", override]))


def test_a_typo_fails_at_compose_time_with_the_keys_name():
    with pytest.raises(ConfigCompositionException, match="lrr"):
        _compose(["+experiment=rg", "algo.lrr=0.1"])


def test_a_key_of_another_algorithm_fails_at_compose_time():
    # each algorithm has its own schema: TD3 has no KL target, PPO no replay buffer
    with pytest.raises(ConfigCompositionException, match="kl_target"):
        _compose(["+experiment=td3", "algo.kl_target=0.1"])
    with pytest.raises(ConfigCompositionException, match="buffer_size"):
        _compose(["+experiment=rg", "algo.buffer_size=10"])
    assert type(to_dataclass(_compose(["+experiment=td3"])).algo) is OffPolicyConfig
    assert type(to_dataclass(_compose(["+experiment=no_vsl"])).algo) is ControllerConfig


def test_a_config_built_in_python_gets_its_algorithms_schema():
    assert type(TrainConfig(out_dir="x").algo) is PPOConfig
    cfg = TrainConfig(algo=AlgoConfig(name="ddpg", iterations=3), out_dir="x")
    assert type(cfg.algo) is OffPolicyConfig and cfg.algo.iterations == 3 and cfg.algo.tau == 0.005
    with pytest.raises(ConfigError, match="algo.name='sac'"):
        algo_config("sac")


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


def test_the_learner_registry_and_the_schemas_agree():
    from dvs_rg.algorithms.registry import LEARNERS
    from dvs_rg.config.controllers import CONTROLLERS
    from dvs_rg.config.schemas import algo_schemas

    schemas = algo_schemas()
    assert (*LEARNERS, *CONTROLLERS) == tuple(schemas)
    assert all(schemas[name] is spec.schema for name, spec in LEARNERS.items())
    assert schemas["no_vsl"] is ControllerConfig
    assert all(issubclass(schemas[name], ControllerConfig) for name in CONTROLLERS)
