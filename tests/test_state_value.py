"""dvs_rg.state_value on real SUMO episodes (short windows): a constant plan is its own
projection (the state is worth exactly nothing); a controller that reads the traffic moves
its limits within an episode."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from dvs_rg.algorithms.baselines import PiecewisePlan
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.evaluation.methods import variant_policy
from dvs_rg.evaluation.state_value import main, posted_limits, projection, state_value
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.layouts import controlled_lanes

SIM = replace(SimConfig(), window_end=SimConfig().window_begin + 900)
ENV = EnvConfig(sim=SIM)


def test_a_constant_plan_is_its_own_projection_and_its_state_is_worth_nothing():
    lanes = len(controlled_lanes(SIM))
    plan = tuple([25.0, 18.5, 14.25, 20.0, 30.0][:lanes])
    method = ("plan", "plan", PiecewisePlan((plan,), SIM.window_begin, SIM.window_end), ENV)
    record = state_value(method, [10001, 10002], [20001, 20002], jobs=1)
    assert record["projection"] == list(plan)
    assert record["limit_std_within_episode"] == [0.0] * lanes
    gap = record["policy_minus_projection"]
    assert gap["tts_system_diff"] == 0.0 and gap["tts_system_lo"] == 0.0


def test_a_feedback_controller_moves_its_limits_and_is_scored_against_its_projection():
    method = ("mtfc_lanes", "mtfc_lanes", variant_policy("mtfc_lanes"), ENV)
    record = state_value(method, [10001], [20001, 20002], jobs=2)
    assert max(record["limit_range_within_episode"]) > 1.0  # it reads the traffic: its limits move
    assert record["policy_minus_projection"]["tts_system_diff"] != 0.0
    assert len(record["rows"]) == 4


def test_the_replays_in_processes_post_what_they_post_here():
    from dvs_rg.core.distributed import TaskRunner

    method = ("mtfc_lanes", "mtfc_lanes", variant_policy("mtfc_lanes"), ENV)
    here = posted_limits(method, [10001, 10002])
    pool = TaskRunner(2)
    try:
        there = posted_limits(method, [10001, 10002], pool)
    finally:
        pool.close()
    assert len(there) == 2 and all((a == b).all() for a, b in zip(here, there, strict=True))
    assert (here[0] != here[1]).any()  # two seeds, two episodes: the order is kept


def test_projection_is_the_mean_on_the_limit_grid():
    import numpy as np

    assert projection([np.array([[20.0, 13.0], [21.0, 13.0]]), np.array([[22.004, 14.0]])]) == (21.0, 13.33)


def test_the_command_names_a_bad_target_and_a_bad_job_count(tmp_path, capsys):
    with pytest.raises(SystemExit, match="neither a policy file"):
        main([str(tmp_path / "missing.pt")])
    with pytest.raises(SystemExit):
        main(["no_vsl", "--jobs", "0"])
    assert "--jobs 0 is not allowed" in capsys.readouterr().err


def test_sampled_needs_a_ppo_run_config(tmp_path):
    with pytest.raises(SystemExit, match="--sampled is not allowed for 'no_vsl': no run config.json"):
        main(["no_vsl", "--sampled"])
    from dvs_rg.evaluation.state_value import run_exploration

    (tmp_path / "config.json").write_text('{"algo": {"name": "td3"}}')
    with pytest.raises(Exception, match="a PPO run's \\(this one is 'td3'\\)"):
        run_exploration(tmp_path)
    (tmp_path / "config.json").write_text('{"algo": {"name": "ppo", "exploration": "ar1", "exploration_rho": 0.8}}')
    assert run_exploration(tmp_path / "policy.pt") == ("ar1", 0.8)


def test_episodes_in_a_journal_are_not_run_again(tmp_path, monkeypatch):
    import dvs_rg.rollout.runner as runner
    from dvs_rg.rollout.journal import EpisodeJournal

    method = ("mtfc_lanes", "mtfc_lanes", variant_policy("mtfc_lanes"), ENV)
    first = state_value(method, [10001], [20001], journal=EpisodeJournal(tmp_path / "episodes.jsonl"))

    def no_episode(*args, **kwargs):
        raise AssertionError("an episode ran although the journal holds it")

    monkeypatch.setattr(runner, "run_episodes", no_episode)
    again = state_value(method, [10001], [20001], journal=EpisodeJournal(tmp_path / "episodes.jsonl"))
    assert json.dumps(again) == json.dumps(first)  # NaN where one seed gives no interval
