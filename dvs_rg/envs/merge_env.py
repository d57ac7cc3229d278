"""The freeway merge as a TorchRL environment: raw lane readings in, lane limits out.

``MergeEnv`` emits the raw readings; :func:`make_env` adds :class:`SanitizeReadings` (no
NaN or out-of-range reading reaches a controller) and :class:`LaneNodeFeatures`, which
builds the lane-node features V, the flat 44-vector and the constant adjacency E.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Sequence
from functools import partial

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import Compose, EnvBase, TransformedEnv

from dvs_rg.config.seeds import DEMAND_POOL
from dvs_rg.core.processes import worker_call
from dvs_rg.envs.console import plain_torchrl_logs
from dvs_rg.envs.episodes import DemandSchedule, clip_limits
from dvs_rg.envs.faults import LaneSensorFaults, SanitizeReadings
from dvs_rg.envs.parallel import SumoParallelEnv
from dvs_rg.envs.transforms import LaneDensity, LaneNodeFeatures, SharedLimit
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.layouts import scenario_layout
from dvs_rg.sim.metrics import METRIC_NAMES
from dvs_rg.sim.session import Readings, SumoSession

plain_torchrl_logs()  # torchrl is loaded: its log lines carry no colour codes into files


class MergeEnv(EnvBase):
    """One SUMO simulation of the merge; each step is one control interval.

    Observation: ``lane_occupancy`` and ``lane_speed`` ``[lanes]`` (interval means), the
    reward terms ``v_ma`` and ``npc_share``, ``time`` (s), the episode's ``demand_seed``,
    ``sumo_wall_s`` and ``readings_wall_s`` (wall seconds this episode inside SUMO's step and
    reading SUMO every second, for profiling), and ``metrics`` (TST, AWT, BT, NPC, delay,
    backlog, teleports, clipped actions) for the episode so far: at the final step, the
    episode's. Action: one limit (m/s) per controlled lane in [v_min, v_max]; out-of-range
    values are clipped and counted. The window's end truncates the episode.
    SUMO starts on the first reset, never in ``__init__``.
    """

    batch_locked = True

    def __init__(
        self,
        config: SimConfig | None = None,
        demand_seeds: Sequence[int] | None = None,
        demand_pool: int = DEMAND_POOL,
        seed: int = 0,
        device: str = "cpu",
    ) -> None:
        super().__init__(device=device, batch_size=torch.Size([]))
        self.config = config or SimConfig()
        self.session = SumoSession(self.config)
        self.layout = self.session.layout
        self.schedule = DemandSchedule(demand_seeds, demand_pool, seed)
        self.demand_seed: int | None = None
        #: Resets after this many of the schedule's episodes since ``set_seed`` are placeholders.
        self.episodes_used: int | None = None
        self._make_specs()

    def _make_specs(self) -> None:
        c, lanes = self.config, self.layout.num_lanes
        controlled = len(self.session.controlled_lanes)
        f32 = torch.float32
        unit = partial(Bounded, 0.0, 1.0, dtype=f32, device=self.device)
        self.observation_spec = Composite(
            lane_occupancy=unit(shape=(lanes,)),
            lane_speed=Bounded(
                0.0, 2.0 * self.layout.road_speed_limit, shape=(lanes,), dtype=f32, device=self.device
            ),
            v_ma=unit(shape=(1,)),
            npc_share=unit(shape=(1,)),
            time=Unbounded(shape=(1,), dtype=torch.int64, device=self.device),
            demand_seed=Unbounded(shape=(1,), dtype=torch.int64, device=self.device),
            sumo_wall_s=Unbounded(shape=(1,), dtype=f32, device=self.device),
            readings_wall_s=Unbounded(shape=(1,), dtype=f32, device=self.device),
            metrics=Composite(
                {name: Unbounded(shape=(1,), dtype=f32, device=self.device) for name in METRIC_NAMES}
            ),
        )
        self.action_spec = Bounded(c.v_min, c.v_max, shape=(controlled,), dtype=f32, device=self.device)
        self.reward_spec = Unbounded(shape=(1,), dtype=f32, device=self.device)
        flag = partial(Categorical, 2, shape=(1,), dtype=torch.bool, device=self.device)
        self.done_spec = Composite(done=flag(), terminated=flag(), truncated=flag())

    @property
    def adjacency(self) -> torch.Tensor:
        """The lane graph E (paper Eq. 17), constant for the scenario."""
        return torch.as_tensor(self.layout.adjacency())

    def _observation(self, readings: Readings, v_ma: float, npc_share: float) -> TensorDict:
        metrics = self.session.metrics.as_dict()
        f32, dev = torch.float32, self.device
        return TensorDict(
            {
                "lane_occupancy": torch.as_tensor(readings.occupancy, dtype=f32, device=dev),
                "lane_speed": torch.as_tensor(readings.speed, dtype=f32, device=dev),
                "v_ma": torch.tensor([v_ma], dtype=f32, device=dev),
                "npc_share": torch.tensor([npc_share], dtype=f32, device=dev),
                "time": torch.tensor([self.session.time], dtype=torch.int64, device=dev),
                "demand_seed": torch.tensor([self.demand_seed], dtype=torch.int64, device=dev),
                "sumo_wall_s": torch.tensor([self.session.sumo_wall_s], dtype=f32, device=dev),
                "readings_wall_s": torch.tensor([self.session.readings_wall_s], dtype=f32, device=dev),
                "metrics": TensorDict(
                    {k: torch.tensor([v], dtype=f32, device=dev) for k, v in metrics.items()}, []
                ),
            },
            batch_size=[],
            device=dev,
        )

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        placeholder = self.episodes_used is not None and self.schedule.episode > self.episodes_used
        self.demand_seed = self.schedule.next_seed()
        if placeholder:  # nobody reads it: no SUMO start
            return self.observation_spec.zero().update(self._done(False))
        readings = self.session.reset(self.demand_seed)
        out = self._observation(readings, 0.0, 1.0)
        out.update(self._done(False))
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        c = self.config
        limits, clipped = clip_limits(
            tensordict.get("action").detach().cpu().numpy(),
            c.v_min,
            c.v_max,
            len(self.session.controlled_lanes),
        )
        self.session.metrics.clipped_actions += clipped
        result = self.session.advance(limits)
        out = self._observation(result.readings, result.v_ma, result.npc_share)
        out.set("reward", torch.tensor([result.reward], dtype=torch.float32, device=self.device))
        out.update(self._done(result.done))
        return out

    def _done(self, done: bool) -> dict[str, torch.Tensor]:
        flag = torch.tensor([done], dtype=torch.bool, device=self.device)
        # the window's end is a time limit: truncated, not terminated (values bootstrap)
        return {"done": flag, "truncated": flag.clone(), "terminated": torch.zeros_like(flag)}

    def _set_seed(self, seed: int | None) -> None:
        if seed is not None:
            self.schedule.reseed(seed)

    def placeholder_resets_after(self, episodes: int | None) -> None:
        """Resets after ``episodes`` of the schedule's episodes since ``set_seed`` return the
        observation spec's zeros and start no SUMO (None: every reset runs).

        A training iteration runs the schedule's episodes 1 to ``episodes_per_iteration``
        (:mod:`dvs_rg.training.collection`); the collector resets each env again after its
        last one, and that episode is never stepped: the next iteration reseeds first."""
        self.episodes_used = episodes

    def skip_episode(self) -> int:
        """Pass over the schedule's next episode without running it (its demand seed).

        A training iteration's episodes are the schedule's second onwards after ``set_seed``:
        the first went to a reset that a collector's construction made and discarded
        (:mod:`dvs_rg.training.collection`), and skipping it keeps every batch the same."""
        return self.schedule.next_seed()

    def close(self, *, raise_if_closed: bool = True) -> None:
        self.session.close()
        super().close(raise_if_closed=raise_if_closed)


def make_base_env(
    config: SimConfig | None = None,
    demand_seeds: Sequence[int] | None = None,
    demand_pool: int = DEMAND_POOL,
    seed: int = 0,
) -> MergeEnv:
    """A picklable factory (top-level) for :class:`MergeEnv`, as ParallelEnv workers need."""
    return MergeEnv(config, demand_seeds=demand_seeds, demand_pool=demand_pool, seed=seed)


def make_worker_env(*args, **kwargs) -> MergeEnv:
    """:func:`make_base_env` for a ParallelEnv worker: in a child process it leaves Ctrl-C to
    the parent, which closes its workers (a terminal sends SIGINT to the whole group, and each
    worker printed its own KeyboardInterrupt traceback)."""
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return make_base_env(*args, **kwargs)


def make_env(
    config: SimConfig | None = None,
    demand_seeds: Sequence[int] | None = None,
    demand_pool: int = DEMAND_POOL,
    seed: int = 0,
) -> TransformedEnv:
    """One merge environment with lane-node features, seeded."""
    base = make_base_env(config, demand_seeds, demand_pool, seed)
    env = TransformedEnv(base, _features(base.layout))
    env.set_seed(seed)
    return env


def make_parallel_env(
    config: SimConfig | None = None,
    num_workers: int = 2,
    demand_seeds: Sequence[int] | None = None,
    demand_pool: int = DEMAND_POOL,
    seed: int = 0,
    pipe_timeout: float | None = None,
) -> TransformedEnv:
    """``num_workers`` SUMO processes in a :class:`SumoParallelEnv`; features in the parent.

    ``set_seed`` gives each worker its own seed derived from ``seed`` (torchrl's seed chain),
    so each gets distinct, reproducible demand; with ``demand_seeds`` the list is split
    between workers round-robin. ``pipe_timeout`` (s) bounds the wait for a hung worker.
    """
    factories = []
    for i in range(num_workers):
        seeds = None if demand_seeds is None else list(demand_seeds)[i::num_workers] or list(demand_seeds)
        factories.append(worker_call(make_worker_env, config, seeds, demand_pool, seed + i))
    parallel = SumoParallelEnv(num_workers, factories, daemon=True)
    if pipe_timeout is not None:
        parallel.pipe_timeout = float(pipe_timeout)
    layout = scenario_layout(config or SimConfig())  # read from the network; SUMO not started
    env = TransformedEnv(parallel, _features(layout))
    env.set_seed(seed)
    return env


def _features(layout) -> Compose:
    """Sanitised readings, then lane-node features V, the flat vector, E and the densities."""
    road = layout.road_speed_limit
    return Compose(
        SanitizeReadings(free_speed=road, speed_cap=2.0 * road),
        LaneNodeFeatures(road, adjacency=torch.as_tensor(layout.adjacency())),
        LaneDensity(),
    )


def with_faults(env: TransformedEnv, faults: LaneSensorFaults) -> TransformedEnv:
    """``env`` with sensor ``faults`` on the raw readings, before the sanitiser."""
    env.insert_transform(0, faults)
    return env


def with_shared_limit(env: TransformedEnv) -> TransformedEnv:
    """``env`` with :class:`SharedLimit` appended: one limit for every controlled lane."""
    env.append_transform(SharedLimit(env.full_action_spec_unbatched["action"].shape[-1]))
    return env


def lane_adjacency(config: SimConfig | None) -> torch.Tensor:
    """The lane graph E of the scenario of ``config``."""
    return torch.as_tensor(scenario_layout(config or SimConfig()).adjacency())
