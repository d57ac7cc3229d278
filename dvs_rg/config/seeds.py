"""The demand seed splits, in one place.

- **Training** demands are drawn per worker from ``SeedSequence([run seed, k])``
  (:class:`dvs_rg.envs.episodes.DemandSchedule`): 31-bit numbers, never picked by hand.
- **Validation** seeds, 10001 onwards, are what training selects ``best.pt`` on and what the
  studies tune on (headroom's searches, ``dvs_rg.tune``).
- **Test** seeds, 20001 onwards, are what every reported table is scored on; nothing tunes
  on them.

Each use takes the first ``n`` of a split, so a smaller set is a prefix of a larger one and
an episode cached for one study is the same episode for another.
"""

from __future__ import annotations

from dvs_rg.core.errors import check

VALIDATION_START = 10001
TEST_START = 20001
#: The largest set either split hands out; the two stay disjoint.
SPLIT_SIZE = 10000


def first_validation(n: int) -> tuple[int, ...]:
    """The first ``n`` validation seeds (10001, 10002, ...)."""
    return _split(VALIDATION_START, n, "validation")


def first_test(n: int) -> tuple[int, ...]:
    """The first ``n`` test seeds (20001, 20002, ...)."""
    return _split(TEST_START, n, "test")


def _split(start: int, n: int, name: str) -> tuple[int, ...]:
    check(isinstance(n, int) and 1 <= n <= SPLIT_SIZE, f"{name} seeds", n, f"a count in [1, {SPLIT_SIZE}]")
    return tuple(range(start, start + n))


#: Training's validation set (``env.eval_demand_seeds``'s default).
TRAIN_VALIDATION = first_validation(8)
#: The congested comparison's validation set (conf/experiment/shared/system_objective.yaml).
CONGESTED_VALIDATION = first_validation(12)
#: Distinct training demands per worker (``env.demand_pool``'s default; each warmed up once).
DEMAND_POOL = 16
#: The headroom study's validation set.
HEADROOM_VALIDATION = first_validation(6)
#: ``evaluate``'s default test seeds (a quick table).
EVALUATE_TEST = first_test(8)
#: The test seeds of every claimed result (congested, headroom, references): 24, the
#: brief's minimum for a paired CI.
STUDY_TEST = first_test(24)
