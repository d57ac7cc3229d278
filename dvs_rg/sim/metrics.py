"""Reward terms and episode metrics (docs/METRICS.md), fed one simulation second at a time.

These are pure functions and accumulators: no SUMO here, so every formula is tested on
hand-made numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


def merge_efficiency(ma_speeds: Sequence[float], v_c_min: float, v_max: float, gated: bool = True) -> float:
    """v_MA(t) of paper Eq. 5: normalised mean merge-area speed in [0, 1].

    Gated (the paper's form): 0 when any lane is slower than ``v_c_min``.
    """
    if gated and min(ma_speeds) < v_c_min:
        return 0.0
    mean = sum(ma_speeds) / len(ma_speeds)
    return min(1.0, max(0.0, (mean - v_c_min) / (v_max - v_c_min)))


def safe_share(vehicles: int, conflicts: int) -> float:
    """(M(t) - NPC(t)) / M(t) of paper Eq. 8; 1 when the area is empty."""
    return 1.0 if vehicles == 0 else (vehicles - conflicts) / vehicles


@dataclass
class IntervalReward:
    """Means of v_MA(t) and the safe share over one control interval; r = ½ (v̄_MA + N̄PC)."""

    v_ma_sum: float = 0.0
    safe_sum: float = 0.0
    seconds: int = 0

    def add(self, v_ma: float, safe: float) -> None:
        self.v_ma_sum += v_ma
        self.safe_sum += safe
        self.seconds += 1

    @property
    def v_ma(self) -> float:
        return self.v_ma_sum / self.seconds

    @property
    def npc_share(self) -> float:
        return self.safe_sum / self.seconds

    @property
    def reward(self) -> float:
        return 0.5 * (self.v_ma + self.npc_share)


@dataclass
class EpisodeMetrics:
    """TST, AWT, BT, NPC, delay and the insertion backlog over one window, and the
    system's totals: ``tts_system`` (veh·h spent by every vehicle in the network or
    waiting to be inserted), ``trips`` (arrivals) and ``tst_paper`` (stopped vehicles
    summed over the decision instants, the paper's TST)."""

    window_seconds: int
    tst: float = 0.0
    tts_system_s: float = 0.0
    trips: int = 0
    tst_paper: float = 0.0
    npc: float = 0.0
    vehicles_seen: int = 0
    throughput: int = 0
    delay_sum: float = 0.0
    delay_count: int = 0
    backlog: int = 0
    teleports: int = 0
    clipped_actions: int = 0  # counted by the envs, which clip the actions to [v_min, v_max]
    seconds: int = 0

    def add_second(self, halting: int, conflicts: int, departed: int, entered: int) -> None:
        """One simulated second: stopped vehicles, TTC conflicts, insertions, BT entries."""
        self.tst += halting
        self.npc += conflicts
        self.vehicles_seen += departed
        self.throughput += entered
        self.seconds += 1

    def add_system(self, present: int, arrived: int) -> None:
        """One simulated second: vehicles in the network or queued for insertion, arrivals."""
        self.tts_system_s += present
        self.trips += arrived

    def add_decision(self, stopped: int) -> None:
        """One decision instant: the vehicles standing (< 0.1 m/s) in the network."""
        self.tst_paper += stopped

    def add_delay(self, time_loss: float, depart_delay: float) -> None:
        """A vehicle that departed in the window: its time loss and its depart delay."""
        self.delay_sum += time_loss + depart_delay
        self.delay_count += 1

    @property
    def awt(self) -> float:
        return self.tst / self.vehicles_seen if self.vehicles_seen else 0.0

    @property
    def bt(self) -> float:
        return self.throughput * 3600.0 / self.window_seconds

    @property
    def delay(self) -> float:
        return self.delay_sum / self.delay_count if self.delay_count else 0.0

    def as_dict(self) -> dict[str, float]:
        """The metrics by their table names."""
        return {
            "tst": self.tst,
            "awt": self.awt,
            "bt": self.bt,
            "npc": self.npc,
            "delay": self.delay,
            "backlog": float(self.backlog),
            "tts_system": self.tts_system_s / 3600.0,
            "trips": float(self.trips),
            "tst_paper": self.tst_paper,
            "teleports": float(self.teleports),
            "clipped_actions": float(self.clipped_actions),
        }


METRIC_NAMES = tuple(EpisodeMetrics(1).as_dict())
