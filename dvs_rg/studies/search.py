"""A search over a box that cannot stay near its start: corners, a space-filling design, then CMA-ES.

The old headroom search ran 16 CMA-ES trials from no control (every lane at v_max) and
never set a lane below 21.6 m/s, so it missed the lane drop's best constant plan (lane 0
at v_max, lanes 1-3 at v_min: −13 % ``tts_system``). :func:`box_search` looks at the
whole box first:

1. **corners**: every combination of ``low``/``high`` per dimension (2^n points), or per
   group of dimensions that share a corner (``corner_groups``: a piecewise plan's lane
   keeps one corner over its segments, 2^lanes points instead of 2^(lanes·segments));
2. **space filling**: ``sobol`` points of a scrambled Sobol sequence (scipy's ``qmc``);
3. **CMA-ES** (the ``cmaes`` package), ``cmaes`` evaluations started at the best point
   found, with σ a quarter of the box and the box as bounds.

The objective is deterministic in the search's inputs and its points are drawn from
``seed``, so a search rerun over a cache of the objective (the headroom study's episode
cache) repeats every point and evaluates nothing twice.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dvs_rg.core.errors import check


@dataclass
class SearchResult:
    """The best point, its value, and every evaluation in order (point, value, stage)."""

    best: np.ndarray
    value: float
    history: list[tuple[np.ndarray, float, str]] = field(default_factory=list)

    @property
    def evaluations(self) -> int:
        return len(self.history)

    def stage_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for _, _, stage in self.history:
            counts[stage] = counts.get(stage, 0) + 1
        return counts


def corners(low: np.ndarray, high: np.ndarray, groups: Sequence[Sequence[int]] | None = None) -> list[np.ndarray]:
    """Every corner of the box; with ``groups`` the dimensions of a group share their corner."""
    n = len(low)
    groups = [[i] for i in range(n)] if groups is None else [list(g) for g in groups]
    covered = sorted(i for g in groups for i in g)
    check(covered == list(range(n)), "corner_groups", groups, f"a partition of the {n} dimensions")
    out = []
    for choice in itertools.product((0, 1), repeat=len(groups)):
        x = low.copy()
        for pick, group in zip(choice, groups, strict=True):
            if pick:
                x[group] = high[group]
        out.append(x)
    return out


def space_filling(low: np.ndarray, high: np.ndarray, points: int, seed: int) -> list[np.ndarray]:
    """``points`` points of a scrambled Sobol sequence in the box (a power of two is balanced)."""
    if points <= 0:
        return []
    from scipy.stats import qmc

    sampler = qmc.Sobol(d=len(low), scramble=True, seed=seed)
    m = math.ceil(math.log2(points))
    unit = sampler.random_base2(m)[:points]
    return list(qmc.scale(unit, low, high))


def box_search(
    objective: Callable[[np.ndarray], float],
    low: Sequence[float],
    high: Sequence[float],
    *,
    sobol: int = 16,
    cmaes: int = 24,
    corner_groups: Sequence[Sequence[int]] | None = None,
    seed: int = 0,
    use_corners: bool = True,
    starts: Sequence[Sequence[float]] = (),
) -> SearchResult:
    """Minimise ``objective`` over the box ``[low, high]``: the ``starts`` (points known to
    be good, such as a simpler controller's fit), the corners, ``sobol`` space-filling points,
    then ``cmaes`` CMA-ES evaluations from the best point so far."""
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    check(low.shape == high.shape and low.ndim == 1 and len(low) >= 1, "box", (low.tolist(), high.tolist()),
          "low and high of one length >= 1")  # fmt: skip
    check(bool(np.all(high > low)), "box", (low.tolist(), high.tolist()), "high > low in every dimension")
    check(sobol >= 0 and cmaes >= 0, "budget", (sobol, cmaes), "sobol >= 0 and cmaes >= 0 evaluations")
    history: list[tuple[np.ndarray, float, str]] = []

    def evaluate(x: np.ndarray, stage: str) -> float:
        x = np.clip(np.asarray(x, dtype=float), low, high)
        value = float(objective(x))
        history.append((x, value, stage))
        return value

    for x in starts:
        check(len(x) == len(low), "starts", list(x), f"points of {len(low)} values")
        evaluate(np.asarray(x, dtype=float), "start")
    start = corners(low, high, corner_groups) if use_corners else []
    for x in start:
        evaluate(x, "corner")
    for x in space_filling(low, high, sobol, seed):
        evaluate(x, "sobol")
    if cmaes > 0:
        from cmaes import CMA

        best = min(history, key=lambda h: h[1])[0] if history else (low + high) / 2
        span = high - low
        # CMA-ES in the unit box: one σ for dimensions of different ranges
        optimizer = CMA(mean=(best - low) / span, sigma=0.25, bounds=np.array([[0.0, 1.0]] * len(low)),
                        seed=seed, population_size=max(4, min(8, cmaes)))  # fmt: skip
        left = cmaes
        while left > 0:
            told = []
            for _ in range(optimizer.population_size):
                u = optimizer.ask()
                if left > 0:
                    value = evaluate(low + u * span, "cmaes")
                    left -= 1
                else:  # the last generation's rest: not evaluated, not told
                    break
                told.append((u, value))
            if len(told) == optimizer.population_size:
                optimizer.tell(told)
    check(len(history) > 0, "budget", 0, "at least one evaluation (corners, sobol or cmaes)")
    x, value, _ = min(history, key=lambda h: h[1])
    return SearchResult(x, value, history)
