"""Shared fixtures: a cache folder for built networks and warm-up states, short windows."""

from __future__ import annotations

import functools
import os
from pathlib import Path

import pytest

# Set before any dvs_rg import so that ParallelEnv workers (and their forkserver) inherit it.
os.environ.setdefault("DVS_RG_CACHE", str(Path(__file__).resolve().parents[1] / ".cache" / "dvs-rg-test"))
# One intra-op thread per process, inherited by the subprocesses and workers a test starts:
# make test runs two pytest workers on two cores, and torch's default of one thread per core
# made their small tensor ops wait on each other (the planted-optimum PPO test: 13 s on one
# thread, 32 s on two, beside a training run). Training sets the same for itself.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")


class StartsSumo(BaseException):
    """A test outside the ``sumo`` marker reached SUMO in the pytest process (``make test-fast``
    and ``make test``); a BaseException, so no ``except Exception`` in the code under test hides it."""


#: The test running now in this pytest process, unless it is marked ``sumo`` (``pytest_runtest_protocol``).
_RUNNING: list[str | None] = []


def _starts_sumo() -> StartsSumo:
    test = _RUNNING[-1] if _RUNNING and _RUNNING[-1] else "this test"
    return StartsSumo(f"{test} starts SUMO: mark it sumo, or list its module in tests/conftest.py SUMO_MODULES")


#: make test-fast: SUMO is off limits to every test, marked or not.
_NO_SUMO = bool(os.environ.get("DVS_RG_NO_SUMO"))


def _listed(entry):
    """``entry`` (a SUMO entry point), refused under ``make test-fast`` and, under ``make test``,
    to a test not marked ``sumo`` (by its module in SUMO_MODULES or by its own mark): both fail
    on the test that starts SUMO in this process without the mark."""

    @functools.wraps(entry)
    def guarded(*args, **kwargs):
        if _NO_SUMO or (_RUNNING and _RUNNING[-1] is not None):
            raise _starts_sumo()
        return entry(*args, **kwargs)

    return guarded


import dvs_rg.core.binaries as _binaries  # noqa: E402  (SUMO's entry points, before anything binds them)

for _name in ("sumo_binary", "import_libsumo", "import_traci"):
    setattr(_binaries, _name, _listed(getattr(_binaries, _name)))

from dvs_rg.scenario.network import build_network  # noqa: E402
from dvs_rg.scenario.road import get_scenario  # noqa: E402
from dvs_rg.sim.config import SimConfig  # noqa: E402

#: A short window keeps SUMO tests fast: 4 decisions of 30 s, warmed up from 2700 s.
SHORT = SimConfig(window_begin=3000, window_end=3120)


#: The test modules that start SUMO (marked ``sumo``). ``make test-fast`` runs the others with
#: SUMO's entry points refused to every test, and ``make test`` refuses them to the others'
#: tests (both :func:`_listed`; a test may also carry the mark itself), so a module
#: missing here fails in both. (A SUMO started in a subprocess or a worker process is out of
#: either's reach.)
SUMO_MODULES = frozenset({
    "test_base_controller",
    "test_collectors",
    "test_env",
    "test_errors",
    "test_exploration",
    "test_faults",
    "test_headroom",
    "test_journal",
    "test_layout",
    "test_learning_signal",
    "test_methods",
    "test_mtfc",
    "test_native",
    "test_offpolicy",
    "test_one_home",
    "test_peak_demand",
    "test_planted_controller",
    "test_policy",
    "test_ray",
    "test_recovery",
    "test_replay",
    "test_roads",
    "test_rule",
    "test_sb3_reference",
    "test_scenario",
    "test_scenario_family",
    "test_session",
    "test_state_dependent",
    "test_state_value",
    "test_switch",
    "test_train",
    "test_tune",
    "test_varying_traffic",
})


#: The slowest modules (minutes each, measured alone with ``--durations``), run first: the
#: two workers take whole modules (``--dist loadfile``), so a long module started last ran
#: alone at the end (about a minute of the suite's wall time). test_ray goes beside
#: test_train: in one full run that started it beside test_recovery's drills, the Ray sweep's
#: local cluster went short of CPU and took 311 s instead of 124 (the suite 1416 s, not 1230).
SLOWEST_FIRST = ("test_train", "test_ray", "test_resume_safety", "test_recovery", "test_methods", "test_tune",
                 "test_cli_errors", "test_journal", "test_env")  # fmt: skip


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _RUNNING.append(None if item.get_closest_marker("sumo") else item.nodeid)
    try:
        return (yield)
    finally:
        _RUNNING.pop()


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.module.__name__.rpartition(".")[2] in SUMO_MODULES:
            item.add_marker(pytest.mark.sumo)
    rank = {name: i for i, name in enumerate(SLOWEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.module.__name__.rpartition(".")[2], len(rank)))  # stable


@pytest.fixture(scope="session")
def net_file() -> Path:
    return build_network(get_scenario("merge"))


@pytest.fixture
def short_config() -> SimConfig:
    return SHORT


@pytest.fixture(scope="session")
def rg_smoke_run(tmp_path_factory, worker_id) -> Path:
    """``python -m dvs_rg.train +experiment=rg smoke=true``, run once for the whole session
    and read by every module that needs it (test_train, test_policy; each pytest worker is
    a process of its own, so the first one to ask trains it, under a lock, and the others wait).
    Tests read it and copy it before they change it."""
    import subprocess
    import sys

    from filelock import FileLock

    base = tmp_path_factory.getbasetemp()
    # under xdist the parent of each worker's folder is the session's; without it, the parent
    # holds every earlier session's folder, so the run goes in this session's own
    shared = base if worker_id == "master" else base.parent
    out = shared / "rg_smoke_run"
    with FileLock(str(shared / "rg_smoke_run.lock")):
        if not (out / "policy.pt").is_file():
            cmd = [sys.executable, "-m", "dvs_rg.train", "+experiment=rg", "smoke=true", f"hydra.run.dir={out}"]
            proc = subprocess.run(cmd, cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True,
                                  timeout=300, env=os.environ.copy())  # fmt: skip
            assert proc.returncode == 0, proc.stderr[-3000:]
    return out
