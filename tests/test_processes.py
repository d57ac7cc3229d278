"""Worker processes forked from a forkserver that imported torch once, with the parent's
environment variables as they are when each worker is made."""

from __future__ import annotations

import os
import sys

import pytest

from dvs_rg.core.distributed import TaskRunner
from dvs_rg.core.processes import start_method, worker_call, worker_context


def _read(name: str) -> tuple[str | None, bool, str]:
    """A worker's value of variable ``name``, whether torch was imported before the task, and
    its working folder."""
    return os.environ.get(name), "torch" in sys.modules, os.getcwd()


def test_the_default_is_a_forkserver_and_a_bad_method_is_named(monkeypatch):
    monkeypatch.delenv("DVS_RG_START_METHOD", raising=False)
    assert start_method() == "forkserver" and worker_context().get_start_method() == "forkserver"
    monkeypatch.setenv("DVS_RG_START_METHOD", "spawn")
    assert worker_context().get_start_method() == "spawn"
    monkeypatch.setenv("DVS_RG_START_METHOD", "fork")
    with pytest.raises(ValueError, match="DVS_RG_START_METHOD='fork': expected one of forkserver, spawn"):
        start_method()


def test_a_variable_set_after_the_server_started_reaches_the_next_workers(monkeypatch, tmp_path):
    monkeypatch.delenv("DVS_RG_START_METHOD", raising=False)
    monkeypatch.delenv("DVS_RG_PROBE", raising=False)
    runner = TaskRunner(jobs=2)
    try:
        first = runner.map(_read, ["DVS_RG_PROBE"] * 2)  # the forkserver starts here, if not before
    finally:
        runner.close()
    assert first == [(None, True, os.getcwd())] * 2  # torch came with the server's preload
    monkeypatch.setenv("DVS_RG_PROBE", "after")
    monkeypatch.chdir(tmp_path)
    runner = TaskRunner(jobs=2)
    try:
        assert runner.map(_read, ["DVS_RG_PROBE"] * 2) == [("after", True, str(tmp_path))] * 2
    finally:
        runner.close()


def test_a_worker_call_takes_on_the_environment_it_was_made_in(monkeypatch, tmp_path):
    monkeypatch.setenv("DVS_RG_PROBE", "made")
    made_in = os.getcwd()
    call = worker_call(_read, "DVS_RG_PROBE")
    monkeypatch.setenv("DVS_RG_PROBE", "changed")
    monkeypatch.setenv("DVS_RG_OTHER", "gone")
    monkeypatch.chdir(tmp_path)
    assert call()[::2] == ("made", made_in) and "DVS_RG_OTHER" not in os.environ


def test_the_server_started_early_is_the_one_workers_fork_from_and_leaves_the_global_method_unset():
    """``start_server`` (``python -m dvs_rg.train`` calls it before torch loads) starts the
    forkserver that later workers come from, and leaves Python's global start method unset:
    CPython fixes it at ``fork`` as a side effect, and a processes collector, which takes the
    global method, then forked its workers from the training process."""
    import subprocess

    script = (
        "import multiprocessing as mp, os\n"
        "from concurrent.futures import ProcessPoolExecutor\n"
        "from multiprocessing import forkserver\n"
        "from dvs_rg.core.processes import start_server, worker_context\n"
        "start_server()\n"
        "unset = mp.get_start_method(allow_none=True) is None\n"
        "with ProcessPoolExecutor(1, mp_context=worker_context()) as pool:\n"
        "    parent = pool.submit(os.getppid).result()\n"
        "print(unset, parent == forkserver._forkserver._forkserver_pid)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DVS_RG_START_METHOD"}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["True", "True"]
