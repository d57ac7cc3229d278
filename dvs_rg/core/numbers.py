"""Numbers as the tables print them."""

from __future__ import annotations

import math

#: What a table prints for a number that does not exist: the interval of one seed, a change
#: against a mean of zero (``NaN`` in memory, ``null`` in a record: :func:`dvs_rg.core.files.json_text`).
MISSING = "n/a"


def signed(value: float | None, digits: int = 2) -> str:
    """``value`` with its sign and ``digits`` decimals (``+1.25``), or :data:`MISSING` for
    ``None``, NaN or ±inf, as a record read back from JSON holds them."""
    if value is None or not math.isfinite(value):
        return MISSING
    return f"{value:+.{digits}f}"


def interval(diff: float | None, low: float | None, high: float | None, digits: int = 2) -> str:
    """A paired difference and its CI as the tables print it: ``-1.25 [-2.00, -0.50]``."""
    return f"{signed(diff, digits)} [{signed(low, digits)}, {signed(high, digits)}]"
