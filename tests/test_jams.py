"""A jammed episode is found and named: the row's flag and start, the tables' count, the
replay's mark (:mod:`dvs_rg.sim.jams`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dvs_rg.algorithms.baselines import no_control_policy
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.evaluation.paired import paired_differences, paired_markdown
from dvs_rg.evaluation.replay import replay
from dvs_rg.evaluation.tables import markdown, table
from dvs_rg.rollout.runner import run_episodes
from dvs_rg.sim.jams import JAM_MINUTES, NONE, jam_fields, jam_start

INTERVAL, BEGIN = 30, 3000


def _running(arrivals, stopped):
    """Running trips and stopped vehicle-seconds from per-interval arrivals and mean stopped."""
    return np.cumsum(arrivals).tolist(), np.cumsum(np.asarray(stopped) * INTERVAL).tolist()


def test_no_arrivals_with_vehicles_standing_is_a_jam_from_its_first_quiet_interval():
    arrivals = [30] * 40 + [0] * 40
    stopped = list(range(0, 800, 10))
    assert jam_start(*_running(arrivals, stopped), INTERVAL, BEGIN) == BEGIN + 40 * INTERVAL
    assert jam_fields(*_running(arrivals, stopped), INTERVAL, BEGIN) == {"jammed": 1.0, "jam_start": 4200.0}


@pytest.mark.parametrize(
    "arrivals, stopped",
    [
        ([30] * 80, [50] * 80),  # a queue that still discharges
        ([5] * 10 + [0] * 70, [0] * 80),  # an empty road at night: nothing arrives, nothing stands
        ([30] * 40 + [0] * (JAM_MINUTES * 2 - 1) + [30] * 31, [100] * 80),  # a pause shorter than the span
        ([30] * 40 + [0] * 40, [300] * 40 + list(range(300, 0, -8)) + [0] * 2),  # a queue that drains
    ],
)
def test_flowing_draining_or_empty_roads_are_not_jams(arrivals, stopped):
    stopped = stopped[:80]
    assert jam_start(*_running(arrivals, stopped), INTERVAL, BEGIN) == NONE


class ClosedRoad:
    """No control, with every edge after the bottleneck closed (0.01 m/s) from the first
    interval on: a planted jam."""

    def __call__(self, env):
        session = env.base_env.session
        inner = no_control_policy(env)
        closed = []

        def policy(td):
            if not closed:
                for edge in session.layout.throughput_edges:
                    session._lib.edge.setMaxSpeed(edge, 0.01)
                closed.append(True)
            return inner(td)

        return policy


WINDOW = replace(EnvConfig(), sim=replace(EnvConfig().sim, window_end=3900))


@pytest.mark.sumo
def test_a_planted_closure_is_flagged_by_the_episode_shown_in_the_tables_and_marked_by_replay(capsys):
    closed, = run_episodes(ClosedRoad(), WINDOW, [20001])
    free, = run_episodes(None, WINDOW, [20001])
    assert closed["jammed"] == 1.0 and BEGIN <= closed["jam_start"] < 3900 - JAM_MINUTES * 60
    assert free["jammed"] == 0.0 and free["jam_start"] == NONE
    rows = [{"method": "no_vsl", "run": "no_vsl", **free}, {"method": "closed", "run": "closed", **closed}]
    assert "| closed | 1 (1 jammed) |" in markdown(table(rows))
    assert "| no_vsl | 1 |" in markdown(table(rows))
    assert "| closed | 1 (1 jammed) |" in paired_markdown(paired_differences(rows, ("tts_system",)), ("tts_system",))
    result = replay(("closed", "closed", ClosedRoad(), WINDOW), 20001, progress=False)
    assert result["metrics"]["jam_start"] == closed["jam_start"]
    out = capsys.readouterr().out
    assert f"!! jammed from {closed['jam_start']:.0f} s" in out
    # no control posts v_max throughout: the replay shows limits that never move
    assert set(result["limit_range"]) == {0.0} and "limits over the episode (min-max m/s): " in out



@pytest.mark.sumo
def test_with_teleporting_on_the_closed_road_teleports_its_vehicles_and_the_row_counts_them():
    from dvs_rg.evaluation.evaluate import with_teleport
    from dvs_rg.evaluation.methods import Method

    (method,) = with_teleport([Method("closed", "closed", ClosedRoad(), WINDOW)], 60)
    assert method.env_cfg.sim.time_to_teleport == 60 and WINDOW.sim.time_to_teleport == -1
    (row,) = run_episodes(method.policy, method.env_cfg, [20001])
    assert row["teleports"] > 0


def test_evaluate_refuses_a_time_to_teleport_that_sumo_would_misread(capsys):
    from dvs_rg.evaluation.evaluate_cli import parse

    with pytest.raises(SystemExit):
        parse(["--out", "eval/", "--time-to-teleport", "0"])
    assert "--time-to-teleport=0 is not allowed: -1 (never) or seconds > 0" in capsys.readouterr().err
