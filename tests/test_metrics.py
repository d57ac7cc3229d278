"""Reward terms, TTC and episode metrics on small hand-checked cases (docs/METRICS.md)."""

from __future__ import annotations

import math

import pytest

from dvs_rg.sim.metrics import EpisodeMetrics, IntervalReward, merge_efficiency, safe_share
from tests.safety_oracle import lane_conflicts, time_to_collision


def test_merge_efficiency_gated_and_dense():
    # mean 19.165 -> (19.165 - 5) / (33.33 - 5) = 0.5
    speeds = [19.165] * 6
    assert merge_efficiency(speeds, 5.0, 33.33) == pytest.approx(0.5)
    # one lane below v_c,min: gated is 0, dense still counts the mean
    slow = [4.0, 20.0, 20.0, 20.0, 20.0, 20.0]
    assert merge_efficiency(slow, 5.0, 33.33) == 0.0
    mean = sum(slow) / 6
    assert merge_efficiency(slow, 5.0, 33.33, gated=False) == pytest.approx((mean - 5) / 28.33)
    # clipped to [0, 1]: faster than the road limit, or a dense mean below v_c,min
    assert merge_efficiency([40.0] * 6, 5.0, 33.33) == 1.0
    assert merge_efficiency([1.0] * 6, 5.0, 33.33, gated=False) == 0.0


def test_safe_share_and_interval_reward():
    assert safe_share(0, 0) == 1.0
    assert safe_share(10, 3) == pytest.approx(0.7)
    r = IntervalReward()
    r.add(0.5, 1.0)
    r.add(0.0, 0.8)
    r.add(1.0, 0.6)
    assert r.v_ma == pytest.approx(0.5)
    assert r.npc_share == pytest.approx(0.8)
    assert r.reward == pytest.approx(0.65)


def test_time_to_collision():
    assert time_to_collision(20.0, 30.0, 20.0) == pytest.approx(2.0)
    assert time_to_collision(20.0, 20.0, 30.0) == math.inf
    assert time_to_collision(20.0, 25.0, 25.0) == math.inf


def test_lane_conflicts_in_lane_and_beyond():
    # back to front: A at 0 m (30 m/s), B at 25 m (20 m/s, 5 m long), C at 100 m (10 m/s)
    positions, speeds, lengths = [0.0, 25.0, 100.0], [30.0, 20.0, 10.0], [5.0, 5.0, 5.0]
    # A->B gap 20 m, closing 10 m/s: TTC 2 s < 3 -> conflict; B->C gap 70 m, 10 m/s: 7 s
    assert lane_conflicts(positions, speeds, lengths, 3.0) == 1
    assert lane_conflicts(positions, speeds, lengths, 8.0) == 2
    # C's leader beyond the lane: 10 m ahead at 5 m/s -> TTC 2 s
    assert lane_conflicts(positions, speeds, lengths, 3.0, front_leader=(10.0, 5.0)) == 2
    assert lane_conflicts(positions, speeds, lengths, 3.0, front_leader=(10.0, 15.0)) == 1
    assert lane_conflicts([], [], [], 3.0, front_leader=(1.0, 0.0)) == 0
    # exactly at the threshold is not below it
    assert lane_conflicts([0.0, 35.0], [20.0, 10.0], [5.0, 5.0], 3.0) == 0


def test_episode_metrics_on_a_hand_made_window():
    m = EpisodeMetrics(window_seconds=1800)
    m.vehicles_seen = 10  # on the road at the window's begin
    m.add_second(halting=3, conflicts=2, departed=5, entered=4)
    m.add_second(halting=2, conflicts=0, departed=5, entered=6)
    m.add_delay(time_loss=10.0, depart_delay=2.0)
    m.add_delay(time_loss=4.0, depart_delay=0.0)
    assert m.tst == 5
    assert m.awt == pytest.approx(5 / 20)
    assert m.bt == pytest.approx(10 * 3600 / 1800)
    assert m.npc == 2
    assert m.delay == pytest.approx(8.0)
    assert set(m.as_dict()) >= {"tst", "awt", "bt", "npc", "delay", "backlog"}


def test_system_totals_count_queued_vehicles_and_decision_instants():
    m = EpisodeMetrics(window_seconds=3)
    for present, arrived in ((10, 1), (12, 0), (14, 2)):
        m.add_system(present, arrived)
    m.add_decision(4)
    m.add_decision(6)
    d = m.as_dict()
    assert d["tts_system"] == pytest.approx(36 / 3600)
    assert d["trips"] == 3 and d["tst_paper"] == 10
