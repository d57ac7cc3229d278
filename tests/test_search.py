"""The box search finds a planted optimum at a corner and one inside the box, both far from
the start that trapped the old search (every lane at v_max)."""

from __future__ import annotations

import numpy as np
import pytest

from dvs_rg.core.errors import ConfigError
from dvs_rg.studies.search import box_search, corners

LOW, HIGH = 12.88, 30.76
LANES = 4


def _bowl(optimum):
    optimum = np.asarray(optimum, dtype=float)
    return lambda x: float(np.sum(((x - optimum) / (HIGH - LOW)) ** 2))


def test_it_finds_a_corner_optimum():
    # the lane drop's best constant plan: lane 0 at v_max, lanes 1-3 at v_min
    optimum = [HIGH, LOW, LOW, LOW]
    result = box_search(_bowl(optimum), [LOW] * LANES, [HIGH] * LANES, sobol=8, cmaes=8)
    np.testing.assert_allclose(result.best, optimum)
    assert result.stage_counts() == {"corner": 16, "sobol": 8, "cmaes": 8}


def test_it_finds_an_interior_optimum_far_from_no_control():
    optimum = [16.0, 24.5, 14.2, 20.0]  # at least 6 m/s from v_max on every lane
    result = box_search(_bowl(optimum), [LOW] * LANES, [HIGH] * LANES, sobol=16, cmaes=48, seed=1)
    np.testing.assert_allclose(result.best, optimum, atol=0.8)
    # the CMA-ES stage did the refining: the best corner or Sobol point is much farther
    first = min(v for _, v, stage in result.history if stage != "cmaes")
    assert result.value < first / 10


def test_a_flat_objective_is_not_a_stop_at_the_start():
    # only the corner (v_min, ..., v_min) is better: a search that starts at no control and
    # moves locally never sees it
    def cliff(x):
        return -1.0 if np.all(x <= LOW + 1e-9) else 0.0

    result = box_search(cliff, [LOW] * LANES, [HIGH] * LANES, sobol=4, cmaes=0)
    np.testing.assert_allclose(result.best, [LOW] * LANES)


def test_grouped_corners_hold_a_lane_over_its_segments():
    low, high = np.zeros(6), np.ones(6)  # 3 segments x 2 lanes, lane j at j, j+2, j+4
    points = corners(low, high, groups=[[0, 2, 4], [1, 3, 5]])
    assert len(points) == 4
    assert {tuple(p) for p in points} == {(0,) * 6, (1,) * 6, (1, 0) * 3, (0, 1) * 3}


def test_the_same_seed_repeats_every_point():
    objective = _bowl([20.0, 18.0, 25.0, 14.0])
    a = box_search(objective, [LOW] * LANES, [HIGH] * LANES, sobol=4, cmaes=10, seed=3)
    b = box_search(objective, [LOW] * LANES, [HIGH] * LANES, sobol=4, cmaes=10, seed=3)
    assert [tuple(x) for x, _, _ in a.history] == [tuple(x) for x, _, _ in b.history]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"low": [1, 2], "high": [2, 1]}, "high > low"),
        ({"low": [1], "high": [2], "sobol": -1}, "sobol"),
        ({"low": [1, 2], "high": [2, 3], "corner_groups": [[0]]}, "partition"),
    ],
)
def test_bad_boxes_and_budgets_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        box_search(lambda x: 0.0, **kwargs)
