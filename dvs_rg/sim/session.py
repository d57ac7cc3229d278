"""One libsumo simulation per process: warm-up, cheap resets, control intervals.

A :class:`SumoSession` owns the process's libsumo instance (libsumo runs one simulation per
process; a second ``start`` silently replaces the first). It starts SUMO lazily, on the
first :meth:`SumoSession.reset`, so that objects holding a session can be built and pickled
freely. Reset restarts SUMO from a saved warm-up state (``--load-state``): about 15 ms and
bit-identical episodes.
"""

from __future__ import annotations

import contextlib
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dvs_rg.core.binaries import compiled_getter, import_libsumo, import_traci, sumo_binary
from dvs_rg.core.files import atomic_path, cache_dir, content_hash
from dvs_rg.scenario.demand import build_demand
from dvs_rg.scenario.layout import Layout
from dvs_rg.scenario.network import build_network
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.incidents import PlacedIncident
from dvs_rg.sim.layouts import controlled_lanes, scenario_layout
from dvs_rg.sim.metrics import EpisodeMetrics, IntervalReward, merge_efficiency, safe_share
from dvs_rg.sim.native import native_readings

_ACTIVE: SumoSession | None = None


@dataclass(frozen=True)
class Readings:
    """Lane readings averaged over the last control interval, in state-lane order."""

    occupancy: np.ndarray  # percent of the lane's length occupied, [num_lanes]
    speed: np.ndarray  # mean speed (m/s); an empty lane reads its speed limit, [num_lanes]


@dataclass(frozen=True)
class IntervalResult:
    """What one control interval produced."""

    readings: Readings
    reward: float
    v_ma: float
    npc_share: float
    done: bool


class SumoSession:
    """The simulation of one scenario, episode after episode, in this process.

    With ``gui`` the episodes run in ``sumo-gui`` driven through TraCI (libsumo cannot drive
    the GUI; TraCI's API mirrors it), with ``gui_args`` added to its command line
    (``--gui-settings-file``, ``--quit-on-end``, ...). Both may be set until :meth:`reset`.
    ``readings`` picks how the per-second readings are taken (:mod:`dvs_rg.sim.native`);
    both passes give identical episodes.
    """

    def __init__(
        self, config: SimConfig, gui: bool = False, gui_args: Sequence[str] = (), readings: str | None = None
    ) -> None:
        self.config = config
        self.gui = gui
        #: The per-second readings' pass: "auto", "native" or "python" (None: ``DVS_RG_READINGS``).
        self.readings = readings
        self.gui_args = list(gui_args)
        #: Called with each interval's limits as SUMO gets them (replay prints and draws them).
        self.on_post: Callable[[np.ndarray], None] | None = None
        self.spec = config.spec()
        self.net_file = build_network(self.spec)
        self.layout: Layout = scenario_layout(config)
        #: The lanes that get one limit each, in action order.
        self.controlled_lanes = controlled_lanes(config)
        self.metrics = EpisodeMetrics(config.window_end - config.window_begin)
        self.time = config.window_begin
        self.sumo_wall_s = 0.0
        self.readings_wall_s = 0.0
        self._started = False
        self._lib = None
        #: The compiled per-second readings (dvs_rg.sim.native), once built; None: Python.
        self._compiled = None
        self._native_tried = False
        self._incident = None

    # -- lifecycle -------------------------------------------------------------------------
    def reset(self, seed: int) -> Readings:
        """Start an episode on demand ``seed`` at the window's begin, vehicles on the road.

        Loads the warm-up state saved one control interval before the window, then simulates
        that interval without control so that the first observation is an interval mean too.
        """
        global _ACTIVE
        lib = self._lib = import_traci() if self.gui else import_libsumo()
        command = self.episode_command(seed)
        if self.gui:
            command = [sumo_binary("sumo-gui"), *command[1:], *self.gui_args]
        if _ACTIVE is not None and _ACTIVE is not self:
            _ACTIVE._started = False
        self._close_lib()
        lib.start(command)
        _ACTIVE = self
        self._started = True
        c = self.config
        lead_in = c.window_begin - c.control_interval
        if int(lib.simulation.getTime()) != lead_in:
            raise RuntimeError(f"{command[-1]} starts at {lib.simulation.getTime()}, not {lead_in}")
        self._start_readings()
        occupancy = np.zeros(self.layout.num_lanes)
        speed = np.zeros(self.layout.num_lanes)
        read_lanes = self._native.lanes if self._native is not None else self._lane_readings
        for _ in range(c.control_interval):
            lib.simulationStep()
            occ, spd = read_lanes()
            occupancy += occ
            speed += spd
        self.time = int(lib.simulation.getTime())
        self._begin_episode()
        self._incident = PlacedIncident.place(lib, self.layout, c.incident(seed))
        return Readings(occupancy / c.control_interval, speed / c.control_interval)

    def close(self) -> None:
        """Close SUMO if this session runs it."""
        if self._started:
            self._close_lib()
        self._started = False

    def _close_lib(self) -> None:
        global _ACTIVE
        if self._lib is not None:
            with contextlib.suppress(Exception):  # libsumo raises when no simulation is loaded
                self._lib.close()
        if _ACTIVE is self:
            _ACTIVE = None

    def episode_command(self, seed: int) -> list[str]:
        """The SUMO command line of an episode on ``seed``: its warm-up state loaded.

        Builds the demand and the warm-up state first if they are not cached.
        """
        spec = self.config.spec(seed) if self.config.seeded_demand else self.spec
        route_file = build_demand(spec, seed)  # at the seed's own level or peak
        state_file = self._warm_state(seed, route_file)
        return self._command(route_file, seed) + ["--load-state", str(state_file)]

    def _command(self, route_file: Path, seed: int) -> list[str]:
        return [
            sumo_binary("sumo"),
            "--net-file", str(self.net_file),
            "--route-files", str(route_file),
            "--step-length", "1",
            "--seed", str(seed),
            "--time-to-teleport", str(self.config.time_to_teleport),
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--duration-log.disable", "true",
        ]  # fmt: skip

    def _warm_state(self, seed: int, route_file: Path) -> Path:
        """The state one interval before the window for ``seed``: warmed up once, then cached.

        The warm-up runs in a fresh ``sumo`` process: libsumo carries its random number
        generators' draw counts from one simulation to the next within a process, so a state
        saved in-process would depend on what the process ran before.
        """
        c = self.config
        lead_in = c.window_begin - c.control_interval
        key = content_hash(
            [self.net_file.parent.name, route_file.parent.name, str(seed), str(c.warmup_begin),
             str(lead_in), str(c.time_to_teleport), "state-v2"]
        )  # fmt: skip
        state_file = cache_dir() / "states" / key / "state.xml"
        if state_file.exists():
            return state_file
        with atomic_path(state_file, suffix=".xml") as tmp:
            cmd = self._command(route_file, seed) + [
                "--begin", str(c.warmup_begin),
                "--end", str(lead_in + 1),  # a save time must lie before the end
                "--save-state.times", str(lead_in),
                "--save-state.files", str(tmp),
                "--save-state.rng", "true",
            ]  # fmt: skip
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0 or not tmp.stat().st_size:
                raise RuntimeError(f"the SUMO warm-up failed ({' '.join(cmd)}):\n{proc.stderr}")
        return state_file

    # -- one episode -----------------------------------------------------------------------
    def _start_readings(self) -> None:
        """Build the compiled per-second readings once per session (a failed build is not
        retried); not under TraCI."""
        if self.gui or self._native_tried:
            return
        self._native_tried = True
        c = self.config
        edges = self._lib.edge.getIDList()
        self._compiled = native_readings(
            self.layout.lane_ids, edges, c.ttc_threshold, c.leader_lookahead, self.readings
        )

    @property
    def _native(self):
        """This episode's compiled readings, or None for the Python pass (always under TraCI)."""
        return None if self.gui else self._compiled

    def _begin_episode(self) -> None:
        lib = self._lib
        layout = self.layout
        self.metrics = EpisodeMetrics(self.config.window_end - self.config.window_begin)
        #: Wall seconds spent inside SUMO's simulationStep this episode (for profiling).
        self.sumo_wall_s = 0.0
        #: Wall seconds spent reading SUMO every simulated second this episode: lane readings,
        #: TTC conflicts, halting counts and delays (the metrics need them every second).
        self.readings_wall_s = 0.0
        self.metrics.vehicles_seen = lib.vehicle.getIDCount()
        self._all_edges = lib.edge.getIDList()
        self._bt_seen: set[str] = set()
        for edge in layout.throughput_edges:
            self._bt_seen.update(lib.edge.getLastStepVehicleIDs(edge))
        self._halting = 0
        self._tracked: dict[str, list[float]] = {}  # departed in window: [depart delay, time loss]
        self._lengths: dict[str, float] = {}
        self._min_gaps: dict[str, float] = {}
        self._ma = layout.merge_indices
        self._controlled = self.controlled_lanes

    def _require_started(self) -> None:
        if not self._started:
            raise RuntimeError(
                "the SUMO session is not running: call reset() first (libsumo runs one "
                "simulation per process; another session in this process may have replaced it)"
            )

    def advance(self, limits: np.ndarray) -> IntervalResult:
        """Post ``limits`` (m/s, one per controlled lane, already in range) for one interval."""
        self._require_started()
        lib = self._lib
        c = self.config
        if self.time >= c.window_end:
            raise RuntimeError(f"the episode ended at {c.window_end} s: call reset()")
        for lane, limit in zip(self._controlled, limits, strict=True):
            lib.lane.setMaxSpeed(lane, float(limit))
        if self.on_post is not None:
            self.on_post(limits)
        interval = IntervalReward()
        n = self.layout.num_lanes
        occupancy = np.zeros(n)
        speed = np.zeros(n)
        gated = c.reward_form == "gated"
        v_road = self.layout.road_speed_limit
        clock = time.perf_counter
        start = clock()
        sumo_s = 0.0
        native = self._native
        incident = self._incident is not None
        for second in range(c.control_interval):
            if incident:
                self._incident.step(lib, self.time + second)
            tick = clock()
            lib.simulationStep()
            sumo_s += clock() - tick
            if native is not None:
                occ, spd, vehicles, conflicts, halting = native.second()
            else:
                occ, spd = self._lane_readings()
                vehicles, conflicts = self._conflicts()
                halting = self._halting_count()
            occupancy += occ
            speed += spd
            interval.add(
                merge_efficiency([spd[i] for i in self._ma], c.v_c_min, v_road, gated),
                safe_share(vehicles, conflicts),
            )
            self._account_second(conflicts, halting)
        self.sumo_wall_s += sumo_s
        self.readings_wall_s += clock() - start - sumo_s
        self.metrics.add_decision(self._halting)
        self.time = int(lib.simulation.getTime())
        done = self.time >= c.window_end
        if done:
            self._end_episode()
        return IntervalResult(
            Readings(occupancy / c.control_interval, speed / c.control_interval),
            interval.reward,
            interval.v_ma,
            interval.npc_share,
            done,
        )

    def _lane_readings(self) -> tuple[np.ndarray, np.ndarray]:
        occupancy = compiled_getter(self._lib, "lane", "getLastStepOccupancy")
        mean_speed = compiled_getter(self._lib, "lane", "getLastStepMeanSpeed")
        ids = self.layout.lane_ids
        return np.array([occupancy(i) for i in ids]), np.array([mean_speed(i) for i in ids])

    def _conflicts(self) -> tuple[int, int]:
        """Vehicles on the state lanes and how many have TTC below the threshold.

        The hot path of every simulated second, so :func:`lane_conflicts` is inlined here
        (one pass, one speed call a vehicle and positions only for closing pairs; ``test_session`` checks the
        two agree). libsumo lists a lane's vehicles back to front; the front vehicle's leader
        beyond the lane comes from ``getLeader``, whose distance excludes its minGap.
        """
        lib = self._lib
        lane_vehicles = compiled_getter(lib, "lane", "getLastStepVehicleIDs")
        position, speed = compiled_getter(lib, "vehicle", "getLanePosition"), compiled_getter(lib, "vehicle", "getSpeed")
        get_leader = compiled_getter(lib, "vehicle", "getLeader")
        lengths, min_gaps = self._lengths, self._min_gaps
        threshold, lookahead = self.config.ttc_threshold, self.config.leader_lookahead
        vehicles = conflicts = 0
        for lane_id in self.layout.lane_ids:
            ids = lane_vehicles(lane_id)
            if not ids:
                continue
            vehicles += len(ids)
            # positions are read only for closing pairs: most pairs are not closing in
            follower = ids[0]
            s_f, p_f = speed(follower), None
            for v in ids[1:]:
                s, p = speed(v), None
                closing = s_f - s
                if closing > 0.0:
                    if p_f is None:
                        p_f = position(follower)
                    p = position(v)
                    length = lengths.get(v)
                    if length is None:
                        length = lengths[v] = lib.vehicle.getLength(v)
                    if p - length - p_f < threshold * closing:
                        conflicts += 1
                follower, s_f, p_f = v, s, p
            leader, distance = get_leader(ids[-1], lookahead)
            if leader:
                closing = s_f - speed(leader)
                if closing > 0.0:
                    front = ids[-1]
                    gap = min_gaps.get(front)
                    if gap is None:
                        gap = min_gaps[front] = lib.vehicle.getMinGap(front)
                    if distance + gap < threshold * closing:
                        conflicts += 1
        return vehicles, conflicts

    def _halting_count(self) -> int:
        halting_number = compiled_getter(self._lib, "edge", "getLastStepHaltingNumber")
        return sum([halting_number(e) for e in self._all_edges])

    def _account_second(self, conflicts: int, halting: int) -> None:
        lib = self._lib
        sim = lib.simulation
        self._halting = halting
        departed = sim.getDepartedIDList()
        for v in departed:
            self._tracked[v] = [lib.vehicle.getDepartDelay(v), 0.0]
        entered = 0
        for edge in self.layout.throughput_edges:
            for v in lib.edge.getLastStepVehicleIDs(edge):
                if v not in self._bt_seen:
                    self._bt_seen.add(v)
                    entered += 1
        for edge in self.layout.exit_edges:
            for v in lib.edge.getLastStepVehicleIDs(edge):
                record = self._tracked.get(v)
                if record is not None:
                    record[1] = lib.vehicle.getTimeLoss(v)
        arrived = sim.getArrivedIDList()
        for v in arrived:
            record = self._tracked.pop(v, None)
            if record is not None:
                self.metrics.add_delay(record[1], record[0])
            self._lengths.pop(v, None)
            self._min_gaps.pop(v, None)
        self.metrics.teleports += sim.getStartingTeleportNumber()
        self.metrics.add_system(lib.vehicle.getIDCount() + len(sim.getPendingVehicles()), len(arrived))
        self.metrics.add_second(halting, conflicts, len(departed), entered)

    def _end_episode(self) -> None:
        lib = self._lib
        for v, (depart_delay, _) in self._tracked.items():
            self.metrics.add_delay(lib.vehicle.getTimeLoss(v), depart_delay)
        self._tracked.clear()
        self.metrics.backlog = len(lib.simulation.getPendingVehicles())
