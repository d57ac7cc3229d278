"""The libsumo session on short windows: warm-up, resets, determinism, limits."""

from __future__ import annotations

import numpy as np
import pytest

from dvs_rg.sim.session import SumoSession


@pytest.fixture(scope="module")
def session():
    from tests.conftest import SHORT

    s = SumoSession(SHORT)
    yield s
    s.close()


def _episode(session, seed, limits):
    session.reset(seed)
    rewards = []
    done = False
    while not done:
        result = session.advance(limits)
        rewards.append(result.reward)
        done = result.done
    return rewards, session.metrics.as_dict()


def test_episode_starts_with_vehicles_on_the_road(session):
    readings = session.reset(11)
    assert session.time == 3000
    assert session._lib.vehicle.getIDCount() > 20
    assert readings.occupancy.shape == (22,) and readings.occupancy.sum() > 0
    assert np.all((readings.occupancy >= 0) & (readings.occupancy <= 1))


def test_same_seed_and_actions_give_identical_metrics_across_resets(session):
    limits = np.array([14.0, 20.0, 25.0, 30.0, 30.76])
    first = _episode(session, 12, limits)
    other = _episode(session, 13, limits)
    again = _episode(session, 12, limits)
    assert first == again
    assert first != other
    rewards, metrics = first
    assert len(rewards) == 4 and all(0.0 <= r <= 1.0 for r in rewards)
    assert metrics["bt"] > 0 and metrics["delay"] > 0


def test_a_cold_warm_up_gives_the_same_episode_as_a_cached_one(tmp_path, monkeypatch, session):
    limits = np.full(5, 22.0)
    cached = _episode(session, 14, limits)
    monkeypatch.setenv("DVS_RG_CACHE", str(tmp_path))
    cold = _episode(session, 14, limits)
    assert cold == cached
    assert list((tmp_path / "states").iterdir())


def test_limits_are_posted_and_lanes_listed_back_to_front(session):
    session.reset(15)
    limits = np.array([13.0, 15.0, 17.0, 19.0, 21.0])
    session.advance(limits)
    lib = session._lib
    posted = [lib.lane.getMaxSpeed(lane) for lane in session.layout.controlled_lanes]
    assert posted == pytest.approx(limits.tolist())
    for lane in session.layout.lane_ids:
        positions = [lib.vehicle.getLanePosition(v) for v in lib.lane.getLastStepVehicleIDs(lane)]
        assert positions == sorted(positions), lane


def test_advancing_past_the_window_is_an_error(session):
    _episode(session, 12, np.full(5, 30.0))
    with pytest.raises(RuntimeError, match="call reset"):
        session.advance(np.full(5, 30.0))


def test_in_process_conflict_count_matches_the_reference_ttc(session):
    """The inlined hot path counts exactly what :func:`lane_conflicts` counts."""
    from tests.safety_oracle import lane_conflicts

    session.reset(16)
    lib = session._lib
    checked = 0
    for _ in range(300):
        lib.simulationStep()
        expected = 0
        for lane in session.layout.lane_ids:
            ids = lib.lane.getLastStepVehicleIDs(lane)
            if not ids:
                continue
            leader = lib.vehicle.getLeader(ids[-1], session.config.leader_lookahead)
            front = None
            if leader is not None and leader[0]:
                front = (leader[1] + lib.vehicle.getMinGap(ids[-1]), lib.vehicle.getSpeed(leader[0]))
            expected += lane_conflicts(
                [lib.vehicle.getLanePosition(v) for v in ids],
                [lib.vehicle.getSpeed(v) for v in ids],
                [lib.vehicle.getLength(v) for v in ids],
                session.config.ttc_threshold,
                front,
            )
        vehicles, conflicts = session._conflicts()
        assert conflicts == expected
        checked += conflicts
    assert checked > 0 and vehicles > 0
