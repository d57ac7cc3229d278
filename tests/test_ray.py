"""Episodes as Ray tasks on a local Ray instance (num_cpus=2): the same rows as a serial run."""

from __future__ import annotations

import sys

import pytest

from dvs_rg.algorithms.baselines import fixed_limits_policy
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.distributed import TaskRunner
from dvs_rg.core.errors import ConfigError
from dvs_rg.evaluation.methods import mtfc_policy
from dvs_rg.rollout.runner import run_all
from dvs_rg.sim.config import SimConfig

SHORT = EnvConfig(sim=SimConfig(scenario="lanedrop", driver="eidm", window_begin=3000, window_end=3240))


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray", reason="the [ray] extra is not installed (CI installs it)")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_evaluation_on_ray_equals_the_serial_run(ray_local):
    methods = [("no_vsl", "no_vsl", None, SHORT), ("mtfc", "mtfc", mtfc_policy(), SHORT),
               ("fixed", "fixed", fixed_limits_policy([20.0] * 4), SHORT)]  # fmt: skip
    seeds = [20001, 20002]
    serial = run_all(methods, seeds, None, jobs=1)
    on_ray = run_all(methods, seeds, None, jobs=1, ray="local")
    assert [row for row, _ in on_ray] == [row for row, _ in serial]
    assert all((a == b).all() for (_, a), (_, b) in zip(on_ray, serial, strict=True))
    assert serial[0][0]["tts_system"] != serial[4][0]["tts_system"]  # the methods differ


def test_headroom_episodes_on_ray_equal_the_serial_ones(ray_local, tmp_path):
    from dvs_rg.rollout.episode_cache import Episodes

    serial = Episodes(tmp_path / "serial.jsonl", jobs=1).run(None, SHORT, [20003, 20004])
    on_ray = Episodes(tmp_path / "ray.jsonl", jobs=1, ray="local").run(None, SHORT, [20003, 20004])
    assert on_ray == serial


def test_without_ray_the_error_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ConfigError, match=r"\.\[ray\]"):
        TaskRunner(1, "local").map(len, [[1]])
    from hydra import compose, initialize_config_dir

    from dvs_rg.training.train import run
    from tests.test_train import ROOT

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(
            "config", overrides=["+experiment=rg", "env.collector=ray", f"out_dir={tmp_path / 'run'}"]
        )
    with pytest.raises(ConfigError, match=r"env.collector=ray needs Ray: .*\.\[ray\]"):
        run(cfg)
    assert not (tmp_path / "run").exists()  # refused before anything is written


def _address(ray) -> str:
    """The running Ray instance's address, as a cluster's is typed (``HOST:PORT``)."""
    return ray.get_runtime_context().gcs_address


def test_a_sweep_runs_its_jobs_on_the_ray_launcher_and_a_lost_job_resumes(ray_local, tmp_path):
    """``-m hydra/launcher=ray_jobs`` with ``hydra.launcher.ray.init.address``: two smoke jobs
    on a running Ray instance (this module's, as a user joins a cluster), each a complete run
    folder. One job's process dies after its first checkpoint (the ``tests.drills.CrashOnce``
    callback, as on a lost node): Ray retries it and ``resume=auto`` goes on from that
    checkpoint (a finished run's ``resume=auto`` does nothing: ``test_resume_safety``)."""
    pytest.importorskip("hydra_plugins.hydra_ray_launcher", reason="the [ray] extra is not installed")
    import json
    import os
    import subprocess

    from tests.test_train import ROOT

    marker = tmp_path / "crashed"
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "dvs_rg.train", "-m", "hydra/launcher=ray_jobs", "+experiment=no_vsl",
           "seed=0,1", "smoke=true", "algo.iterations=2", "resume=auto", f"hydra.sweep.dir={sweep}", "env.num_workers=1",
           "logger.eval_jobs=1", "env.sim.window_end=3120", f"hydra.launcher.ray.init.address={_address(ray_local)}",
           "+hydra.callbacks.crash_once._target_=tests.drills.CrashOnce", f"+hydra.callbacks.crash_once.marker={marker}"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Ray Launcher is launching 2 jobs" in proc.stdout + proc.stderr
    assert marker.exists()
    logs = []
    for seed in (0, 1):
        history = json.loads((sweep / f"no_vsl_seed{seed}" / "history.json").read_text())
        assert [r["iteration"] for r in history] == [0, 1, 2]
        logs.append((sweep / f"no_vsl_seed{seed}" / "train.log").read_text())
    crashed = [log for log in logs if "a fault drill" in log]
    assert len(crashed) == 1
    assert "resuming at iteration 1 of 2" in crashed[0]


def test_a_run_on_ray_workers_equals_one_on_worker_processes(ray_local, tmp_path):
    """``env.collector=ray``: the workers as Ray actors (torchrl's RayCollector) on a running
    Ray instance (``env.ray_address``, this module's) give the run that worker processes
    give, record for record."""
    import json

    from tests.inprocess import train_here
    from tests.test_train import _train

    def learning(folder):
        history = json.loads((folder / "history.json").read_text())
        return [{k: v for k, v in r.items() if k != "timing"} for r in history]

    on_ray = _train(tmp_path, "ray", "env.collector=ray", f"env.ray_address={_address(ray_local)}")  # the command
    on_processes = train_here(tmp_path / "processes", "+experiment=rg", "smoke=true", "env.collector=processes")
    assert learning(on_ray) == learning(on_processes)
    assert "eval" in learning(on_ray)[-1]
    # the workers get the weights before the first batch: no RayCollector UserWarning
    assert "before weight synchronization was initialized" not in (on_ray / "stderr.txt").read_text()


def test_a_ray_runs_validation_fans_out_as_ray_tasks_and_one_job_stays_in_the_run():
    """Several validation jobs are Ray tasks on the CPUs the idle actors hold; one job runs
    in the training process (a Ray task would start a worker that imports torch again)."""
    from dataclasses import replace

    from dvs_rg.config.schemas import EnvConfig, LoggerConfig, TrainConfig
    from dvs_rg.training.validation import validation_runner

    seeds = (10001, 10002)
    two = TrainConfig(env=EnvConfig(collector="ray", eval_demand_seeds=seeds), logger=LoggerConfig(eval_jobs=2))
    runner = validation_runner(two)
    assert (runner.ray_address, runner.jobs, runner.cpus, runner.in_process) == ("local", 2, 0, False)
    one = replace(two, logger=LoggerConfig(eval_jobs=1))
    assert validation_runner(one).in_process
    assert not validation_runner(replace(two, env=replace(two.env, collector="parallel"))).in_process
