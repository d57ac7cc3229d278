"""Every episode pool recovers from a killed worker (:class:`~dvs_rg.core.distributed.TaskRunner`):
the pool is started afresh and the unfinished tasks run again, with the same results; past
its restarts it stops with one line. Evaluation (``--jobs``), validation and the headroom
study's episode cache run on it; the collection workers have their own restarts
(``tests/test_recovery.py``)."""

from __future__ import annotations

import os
import signal
from dataclasses import replace
from pathlib import Path

import pytest

from dvs_rg.config.schemas import EnvConfig, TrainConfig
from dvs_rg.core.distributed import TaskRunner, WorkerPoolLost
from dvs_rg.core.errors import WorkerFailure
from dvs_rg.evaluation.evaluate import evaluate
from dvs_rg.evaluation.methods import rule_policy
from dvs_rg.rollout.episode_cache import Episodes
from dvs_rg.rollout.runner import run_all
from dvs_rg.training.validation import validate
from tests.conftest import SHORT

SEEDS = [20001, 20002, 20003]


def _killed_once(task):
    """``task[1] ** 2``, but the first call (while ``task[0]`` is absent) kills its own process."""
    flag, value = task
    if not Path(flag).exists():
        Path(flag).touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


def _always_killed(task):
    os.kill(os.getpid(), signal.SIGKILL)


class RuleKilledOnce:
    """DVS-Rule, whose first use (while ``flag`` is absent) kills the worker process it runs in."""

    def __init__(self, flag: Path) -> None:
        self.flag = flag
        self.cache_name = "tests.RuleKilledOnce"

    def __call__(self, env):
        if not self.flag.exists():
            self.flag.touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return rule_policy(env)


class AlwaysKilled(RuleKilledOnce):
    """A controller whose every use kills the worker process it runs in."""

    def __call__(self, env):
        os.kill(os.getpid(), signal.SIGKILL)


def test_a_killed_pool_worker_is_replaced_and_every_task_gives_its_result(tmp_path, capfd):
    runner = TaskRunner(2)
    try:
        assert runner.map(_killed_once, [(str(tmp_path / "flag"), v) for v in range(6)]) == [v * v for v in range(6)]
    finally:
        runner.close()
    assert runner.restarts == 1
    assert "restarting the pool (1/2)" in capfd.readouterr().err


def test_a_pool_whose_workers_keep_dying_stops_with_one_line():
    runner = TaskRunner(2, max_restarts=1)
    with pytest.raises(WorkerPoolLost) as info:
        runner.map(_always_killed, [1, 2, 3])
    runner.close()
    assert "died (1 restart(s) used of max_restarts=1); 3 of 3 tasks were left" in str(info.value)
    assert "\n" not in str(info.value) and isinstance(info.value, WorkerFailure)


@pytest.mark.sumo
def test_evaluate_jobs_recovers_a_killed_worker_with_the_same_rows(tmp_path):
    env_cfg = EnvConfig(sim=SHORT)
    alone = run_all([("rule", "rule", rule_policy, env_cfg)], SEEDS, None, jobs=1)
    killed = run_all([("rule", "rule", RuleKilledOnce(tmp_path / "flag"), env_cfg)], SEEDS, None, jobs=2)
    assert [row for row, _ in killed] == [row for row, _ in alone]


@pytest.mark.sumo
def test_validation_recovers_a_killed_worker_with_the_same_scores(tmp_path):
    cfg = TrainConfig()
    cfg = replace(cfg, env=replace(cfg.env, sim=SHORT, eval_demand_seeds=SEEDS))
    expected = validate(rule_policy, cfg, TaskRunner(1))
    runner = TaskRunner(2)
    try:
        assert validate(RuleKilledOnce(tmp_path / "flag"), cfg, runner) == expected
    finally:
        runner.close()
    assert runner.restarts == 1


@pytest.mark.sumo
def test_the_headroom_cache_recovers_a_killed_worker(tmp_path):
    env_cfg = EnvConfig(sim=SHORT)
    expected = Episodes(tmp_path / "a.jsonl", 1).run(rule_policy, env_cfg, SEEDS)
    episodes = Episodes(tmp_path / "b.jsonl", 2)
    try:
        assert episodes.run(RuleKilledOnce(tmp_path / "flag"), env_cfg, SEEDS) == expected
    finally:
        episodes.close()


@pytest.mark.sumo
def test_an_evaluation_whose_workers_keep_dying_stops_with_its_finished_episodes_kept(tmp_path, monkeypatch):
    monkeypatch.setattr("dvs_rg.evaluation.methods.rule_policy", AlwaysKilled(tmp_path / "flag"))
    with pytest.raises(WorkerFailure, match="worker process of the episode pool died"):
        evaluate([], SEEDS, tmp_path / "out", jobs=2)
    # No-VSL's episodes that finished before DVS-Rule's killed the pool are in the journal
    assert 1 <= len((tmp_path / "out" / "episodes.partial.jsonl").read_text().splitlines()) <= len(SEEDS)
