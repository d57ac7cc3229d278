"""Time-to-collision and potential collisions, computed from lane-ordered vehicles.

TTC = bumper-to-bumper gap / (v_follower - v_leader), defined only when the follower is
faster (docs/METRICS.md). No SSM device: this costs a fraction of the simulation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def time_to_collision(gap: float, v_follower: float, v_leader: float) -> float:
    """TTC in seconds; ``inf`` when the follower is not closing in on its leader."""
    closing = v_follower - v_leader
    if closing <= 0.0:
        return math.inf
    return max(gap, 0.0) / closing


def lane_conflicts(
    positions: Sequence[float],
    speeds: Sequence[float],
    lengths: Sequence[float],
    threshold: float,
    front_leader: tuple[float, float] | None = None,
) -> int:
    """Vehicles of one lane whose TTC with their leader is below ``threshold``.

    Vehicles are ordered back to front (as libsumo lists a lane's vehicles): ``positions``
    ascending front-bumper positions, ``lengths`` the vehicles' lengths. ``front_leader`` is
    ``(gap, speed)`` of the front vehicle's leader beyond the lane, or ``None`` if it has none.
    This is the per-second hot path: TTC < threshold is tested as gap < threshold · closing.
    """
    count = 0
    last = len(positions) - 1
    for i in range(last):
        closing = speeds[i] - speeds[i + 1]
        if closing > 0.0 and positions[i + 1] - lengths[i + 1] - positions[i] < threshold * closing:
            count += 1
    if front_leader is not None and last >= 0:
        gap, v_leader = front_leader
        closing = speeds[last] - v_leader
        if closing > 0.0 and gap < threshold * closing:
            count += 1
    return count
