"""A demand peak that comes and goes within an episode, at a time drawn per demand seed.

The volume scale over time is a trapezoid: ``shoulder`` before the peak, a linear ramp of
``ramp`` s up to ``level``, ``level`` for ``duration`` s, a linear ramp back down and
``shoulder`` again. A :class:`Peak` is drawn from the demand seed alone
(:meth:`dvs_rg.sim.config.SimConfig.peak`), so every controller meets the same day, and
none but an oracle knows when its peak comes.

The demand is given on a grid of ``step`` s (:func:`grid_scales`): each cell's volume is the
exact mean of the scale over the cell, so the expected departures integrate the profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Peak:
    """One seed's peak: the volume scale ``shoulder`` off the peak and ``level`` on it, full
    from ``onset`` (s, simulation time) for ``duration`` s, with ramps of ``ramp`` s each side."""

    shoulder: float
    level: float
    onset: int
    duration: int
    ramp: int

    @property
    def end(self) -> int:
        """When the full level ends and the ramp down begins (s)."""
        return self.onset + self.duration

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """The profile's corners: times (s) and scales, linear between them."""
        times = [self.onset - self.ramp, self.onset, self.end, self.end + self.ramp]
        return np.array(times, dtype=float), np.array([self.shoulder, self.level, self.level, self.shoulder])

    def scale(self, t: float | np.ndarray) -> float | np.ndarray:
        """The volume scale at time(s) ``t`` (s)."""
        x, y = self.knots()
        return np.interp(t, x, y)

    def mean_scale(self, begin: float, end: float) -> float:
        """The exact mean of the scale over ``[begin, end)`` (the profile is piecewise linear)."""
        x, _ = self.knots()
        points = np.unique(np.concatenate([[begin, end], x[(x > begin) & (x < end)]]))
        values = self.scale(points)
        return float(np.sum((values[1:] + values[:-1]) / 2 * np.diff(points)) / (end - begin))


def draw_peak(
    u: np.ndarray, shoulder: tuple[float, float], level: tuple[float, float],
    onset: tuple[int, int], duration: tuple[int, int], ramp: int,
) -> Peak:  # fmt: skip
    """The peak of four uniform draws ``u`` in [0, 1): shoulder, level, onset (absolute
    seconds) and duration each uniform in its ``[low, high]`` (times in whole seconds)."""
    a, b, c, d = (float(v) for v in u)
    return Peak(
        shoulder=round(shoulder[0] + a * (shoulder[1] - shoulder[0]), 4),
        level=round(level[0] + b * (level[1] - level[0]), 4),
        onset=int(onset[0] + int(c * (onset[1] - onset[0] + 1))),
        duration=int(duration[0] + int(d * (duration[1] - duration[0] + 1))),
        ramp=int(ramp),
    )


def grid_scales(peak: Peak, step: int, end: int) -> tuple[float, ...]:
    """The mean scale of each ``step``-second cell of ``[0, end)``: the demand's time grid."""
    cells = -(-end // step)
    return tuple(round(peak.mean_scale(i * step, (i + 1) * step), 6) for i in range(cells))
