"""What both environment front ends share: the demand seed of each episode, action checks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dvs_rg.config.seeds import DEMAND_POOL
from dvs_rg.core.errors import ConfigError, check


class DemandSchedule:
    """The demand seed of each episode, reproducible from one base seed.

    With ``seeds`` the episodes cycle through them in order (evaluation on held-out demand).
    Otherwise episode ``k`` of an environment seeded ``s`` gets a seed drawn from
    ``SeedSequence([s, k % pool])``: distinct per worker (each has its own ``s``), and at most
    ``pool`` demands, hence warm-ups, per worker.
    """

    def __init__(self, seeds: Sequence[int] | None = None, pool: int = DEMAND_POOL, base: int = 0) -> None:
        check(pool >= 1, "demand_pool", pool, "a whole number >= 1")
        if seeds is not None:
            seeds = [int(s) for s in seeds]
            check(len(seeds) > 0, "demand_seeds", seeds, "a non-empty list of seeds, or null")
            for s in seeds:
                check(s >= 0, "demand_seeds", seeds, "seeds >= 0")
        self.seeds = seeds
        self.pool = pool
        self.base = base
        self.episode = 0

    def reseed(self, base: int) -> None:
        """Restart the schedule from ``base`` (reduced to 32 bits, as SUMO's --seed needs)."""
        self.base = int(base) % (2**31)
        self.episode = 0

    def next_seed(self) -> int:
        """The demand (and SUMO) seed of the next episode."""
        k = self.episode
        self.episode += 1
        if self.seeds is not None:
            return self.seeds[k % len(self.seeds)]
        state = np.random.SeedSequence([self.base, k % self.pool]).generate_state(1)[0]
        return int(state) % (2**31)


#: Differences (m/s) below this are float rounding, not an out-of-range action.
ROUNDING = 1e-4


def clip_limits(action: np.ndarray, v_min: float, v_max: float, lanes: int) -> tuple[np.ndarray, int]:
    """``action`` (m/s, one per controlled lane) clipped to [v_min, v_max], and how many were out.

    A non-finite value or a wrong length is an error, never sent to SUMO.
    """
    action = np.asarray(action, dtype=np.float64).reshape(-1)
    if action.shape != (lanes,):
        raise ConfigError(
            f"action has {action.size} values {action.tolist()}: expected {lanes}, one per controlled lane"
        )
    if not np.isfinite(action).all():
        raise ConfigError(
            f"action={action.tolist()} is not allowed: speed limits must be finite numbers in "
            f"[v_min={v_min}, v_max={v_max}] m/s"
        )
    clipped = np.clip(action, v_min, v_max)
    # float32 actions at a bound (30.76 is 30.7600002 in float32) are not counted as clipped
    return clipped, int(np.count_nonzero(np.abs(clipped - action) > ROUNDING))
