"""The compiled per-second readings (dvs_rg.sim.native) read what the Python pass reads."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from dvs_rg.sim import native
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.native import NativeBuildError, library_path, native_readings
from dvs_rg.sim.session import SumoSession

#: Ten decisions with limits drawn per lane: queues, closing pairs and halting vehicles.
WINDOW = SimConfig(window_begin=3000, window_end=3300)


def _episode(readings: str, seed: int, plans: np.ndarray):
    session = SumoSession(WINDOW, readings=readings)
    try:
        first = session.reset(seed)
        steps = [(first.occupancy.tolist(), first.speed.tolist())]
        for limits in plans:
            r = session.advance(limits)
            steps.append(
                (r.readings.occupancy.tolist(), r.readings.speed.tolist(), r.reward, r.v_ma, r.npc_share)
            )
        assert r.done
        return steps, session.metrics.as_dict(), session._native is not None
    finally:
        session.close()


@pytest.mark.parametrize("seed", [21, 22])
def test_the_compiled_pass_gives_the_python_pass_episode_exactly(seed):
    plans = np.random.default_rng(seed).uniform(WINDOW.v_min, WINDOW.v_max, size=(10, 5))
    python, native_run = _episode("python", seed, plans), _episode("native", seed, plans)
    assert python[2] is False and native_run[2] is True
    assert native_run[:2] == python[:2]
    assert python[1]["npc"] > 0 and python[1]["tst"] > 0  # conflicts and halts were counted


def test_each_second_reads_what_python_reads():
    session = SumoSession(WINDOW, readings="native")
    try:
        session.reset(23)
        lib, compiled = session._lib, session._native
        checked = 0
        for _ in range(200):
            lib.simulationStep()
            occupancy, speed, vehicles, conflicts, halting = compiled.second()
            want_occupancy, want_speed = session._lane_readings()
            assert occupancy.tolist() == want_occupancy.tolist() and speed.tolist() == want_speed.tolist()
            assert (vehicles, conflicts) == session._conflicts()
            assert halting == session._halting_count()
            checked += conflicts
        assert checked > 0
    finally:
        session.close()


@pytest.fixture
def fresh_build(tmp_path, monkeypatch):
    """An empty cache folder and no library built or loaded in this process yet."""
    monkeypatch.setenv("DVS_RG_CACHE", str(tmp_path))
    library_path.cache_clear()
    native._load.cache_clear()
    yield tmp_path
    library_path.cache_clear()
    native._load.cache_clear()


def test_the_library_is_built_once_into_the_cache(fresh_build):
    built = library_path()
    assert built.is_relative_to(fresh_build / "native")
    stamp = built.stat().st_mtime_ns
    library_path.cache_clear()
    assert library_path() == built and built.stat().st_mtime_ns == stamp
    assert [p.name for p in built.parent.iterdir()] == ["readings.so"]  # no temporary left


def test_without_a_compiler_auto_falls_back_and_native_is_an_error(fresh_build, monkeypatch):
    monkeypatch.setenv("CXX", "no-such-c++")
    lanes, edges = ["m5_0"], ["m5"]
    with pytest.raises(NativeBuildError, match="readings=native.*no C\\+\\+ compiler 'no-such-c\\+\\+'"):
        native_readings(lanes, edges, 3.0, 250.0, "native")
    native._warn_once.cache_clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert native_readings(lanes, edges, 3.0, 250.0, "auto") is None
    assert any("using Python" in str(w.message) for w in caught)
    assert native_readings(lanes, edges, 3.0, 250.0, "python") is None
    assert not (fresh_build / "native").exists()


def test_a_bad_mode_names_the_value_and_the_choices(monkeypatch):
    monkeypatch.setenv("DVS_RG_READINGS", "fast")
    with pytest.raises(ValueError, match="DVS_RG_READINGS='fast': expected one of auto, native, python"):
        native_readings(["m5_0"], ["m5"], 3.0, 250.0)
