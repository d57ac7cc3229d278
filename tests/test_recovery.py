"""A SUMO worker that dies or hangs mid-training: restarted, or a clear stop and a resume."""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import torch

from dvs_rg.training.checkpoint import load_checkpoint
from tests.inprocess import train_here

ROOT = Path(__file__).resolve().parents[1]
#: 3 iterations of 20 decisions (a fault after the first checkpoint leaves two to run), one
#: validation seed, a checkpoint every iteration.
SHORT_RUN = ["+experiment=rg", "env.sim.window_end=3600", "algo.iterations=3", "algo.epochs=1",
             "env.eval_demand_seeds=[10001]", "env.demand_pool=2", "logger.eval_every=100",
             "logger.checkpoint_every=1", "logger.progress=false"]  # fmt: skip


def _command(out: Path, *overrides: str) -> list[str]:
    return [sys.executable, "-m", "dvs_rg.train", *SHORT_RUN, f"hydra.run.dir={out}", *overrides]


def _children(pid: int) -> dict[int, bytes]:
    """``{pid: command line}`` of the children of process ``pid``."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid:
            found[int(entry.name)] = cmdline
    return found


def _workers(pid: int) -> list[int]:
    """The ParallelEnv workers of process ``pid``: the children of its forkserver (the
    default start method, :mod:`dvs_rg.core.processes`), or its spawned children."""
    found = []
    for child, cmdline in _children(pid).items():
        if b"spawn_main" in cmdline:
            found.append(child)
        elif b"forkserver" in cmdline:
            found.extend(_children(child))
    return sorted(found)


def _fault_after_first_checkpoint(proc: subprocess.Popen, out: Path, sig: int, workers: int = 2) -> float:
    """Wait for iteration 1's checkpoint, send ``sig`` to a worker; the time it was sent."""
    deadline = time.monotonic() + 240
    while not (out / "checkpoint.pt").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no checkpoint within 240 s"
        time.sleep(0.2)
    found = _workers(proc.pid)
    assert len(found) == workers, found
    os.kill(found[-1], sig)
    return time.monotonic()


def _same_run(a: dict, b: dict) -> None:
    assert a["iteration"] == b["iteration"] == 3
    for name, tensor in a["actor"].items():
        torch.testing.assert_close(b["actor"][name], tensor, rtol=0, atol=0, msg=name)
    assert a["history"][-1]["eval"] == b["history"][-1]["eval"]


def test_a_hung_worker_is_restarted_and_the_run_ends_as_an_uninterrupted_one(tmp_path):
    train_here(tmp_path / "reference", *SHORT_RUN)  # the uninterrupted run, in this process
    out = tmp_path / "hung"
    proc = subprocess.Popen(_command(out, "env.pipe_timeout=10"), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        _fault_after_first_checkpoint(proc, out, signal.SIGSTOP)
        log, _ = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, log[-3000:]
    assert re.search(r"SUMO worker 1 (\(pid \d+\) )?hung \(no answer in 10 s\) during iteration \d", log), (
        log[-3000:]
    )
    assert "restarting the workers (1/2)" in log
    _same_run(load_checkpoint(tmp_path / "reference"), load_checkpoint(out))


def test_a_killed_worker_without_restarts_stops_clearly_and_resume_finishes_the_run(tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen(_command(out, "env.max_worker_restarts=0"), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        killed_at = _fault_after_first_checkpoint(proc, out, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
        stopped_after = time.monotonic() - killed_at
    finally:
        proc.kill()
    assert proc.returncode == 3, err[-3000:]
    assert stopped_after < 20.0, stopped_after  # detection in ms; the rest is the parent's teardown
    match = re.search(r"SUMO worker 1 \(pid \d+\) died during iteration (\d)", err)
    assert match, err[-3000:]
    saved = load_checkpoint(out)  # written before the fault, intact
    assert saved["iteration"] >= 1 and (out / "history.json").read_text().startswith("[")
    command = err.split("Resume with: ", 1)[1].strip()
    assert command.startswith("python -m dvs_rg.train ") and f"resume={out}" in command
    args = shlex.split(command)[3:]
    resumed = subprocess.run([sys.executable, "-m", "dvs_rg.train", *args], cwd=ROOT, capture_output=True,
                             text=True, timeout=600)  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert load_checkpoint(out)["iteration"] == 3


def test_a_killed_worker_process_of_the_processes_collector_is_replaced_and_the_run_is_unchanged(tmp_path):
    """``env.collector=processes`` with 3 workers (any number works): a worker killed
    mid-run is replaced with the learner's current weights, its iteration repeats with the
    same seeds, and the run ends as an uninterrupted one."""
    run = ["env.collector=processes", "env.num_workers=3", "algo.iterations=3", "env.sim.window_end=3360"]
    train_here(tmp_path / "reference", *SHORT_RUN, *run)
    out = tmp_path / "killed"
    proc = subprocess.Popen(_command(out, *run), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)  # fmt: skip
    try:
        _fault_after_first_checkpoint(proc, out, signal.SIGKILL, workers=3)
        log, _ = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, log[-3000:]
    assert "a processes worker failed during iteration" in log, log[-3000:]
    assert "restarting the workers (1/2)" in log
    a, b = load_checkpoint(tmp_path / "reference"), load_checkpoint(out)
    assert a["iteration"] == b["iteration"] == 3
    for name, tensor in a["actor"].items():
        torch.testing.assert_close(b["actor"][name], tensor, rtol=0, atol=0, msg=name)
