"""Gridlock, found and named: an episode in which traffic stops for good.

Teleporting is off (``time_to_teleport: -1``), so a network that locks up stays locked: no
vehicle arrives any more while the stopped ones stay or grow. One such episode can carry a
mean (DVS-RG seed 0 under 10 % sensor dropout on demand seed 20008: 824 veh·h against about
136), so every episode row says whether it jammed and when (``jammed``, ``jam_start``), the
tables count jammed episodes per method, and ``replay`` prints the moment.

An episode is jammed from the first control interval after which, for :data:`JAM_MINUTES`
minutes, no vehicle arrives while vehicles stand (the mean number stopped is above zero and
does not fall over that span).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: Minutes without an arrival, with vehicles stopped, that make a jam.
JAM_MINUTES = 5
#: ``jam_start`` of an episode that did not jam (a number, so rows compare and parse as floats).
NONE = -1.0


def jam_start(trips: Sequence[float], tst: Sequence[float], interval: int, begin: int) -> float:
    """The second at which the episode jammed, or :data:`NONE`. ``trips`` and ``tst`` are the running
    arrivals and stopped vehicle-seconds at the end of each control interval of ``interval``
    seconds, from the window's first second ``begin``."""
    arrived = np.diff(np.asarray(trips, dtype=float), prepend=0.0)
    stopped = np.diff(np.asarray(tst, dtype=float), prepend=0.0) / interval
    span = math.ceil(JAM_MINUTES * 60 / interval)
    for k in range(len(arrived) - span + 1):
        quiet = not arrived[k : k + span].any()
        if quiet and stopped[k : k + span].min() > 0 and stopped[k + span - 1] >= stopped[k]:
            return float(begin + k * interval)
    return NONE


def as_fields(start: float) -> dict[str, float]:
    """An episode row's ``{"jammed": 1.0 or 0.0, "jam_start": second or -1}`` for a jam's start."""
    return {"jammed": 0.0 if start == NONE else 1.0, "jam_start": start}


def jam_fields(trips: Sequence[float], tst: Sequence[float], interval: int, begin: int) -> dict[str, float]:
    """The row fields of one episode (:func:`jam_start`, :func:`as_fields`)."""
    return as_fields(jam_start(trips, tst, interval, begin))


def count(rows: Sequence[dict]) -> int | None:
    """Jammed episodes among ``rows``; None where no row says (rows made before the flag)."""
    flags = [r["jammed"] for r in rows if "jammed" in r]
    return int(sum(flags)) if flags else None


def shown(episodes: int, jammed: int | None) -> str:
    """A table's episode count, with the jammed ones where there are any: ``24 (1 jammed)``."""
    return f"{episodes} ({jammed} jammed)" if jammed else str(episodes)
