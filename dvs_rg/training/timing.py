"""Where a training iteration's wall time goes: SUMO, reading SUMO, waiting, the learner.

The workers report, per episode and cumulatively, their seconds inside SUMO's
``simulationStep`` (``sumo_wall_s``) and reading SUMO every simulated second
(``readings_wall_s``). From a batch ``[workers, time]`` this module takes each step's
increments and splits the iteration into:

- ``sumo_s``: a worker's mean SUMO time, the denominator of ``iteration_over_sumo``;
- ``readings_s``: a worker's mean time reading SUMO (the metrics need it every second);
- ``critical_s``: the workers' own time (SUMO plus readings) on the critical path. With
  ``per_step_sync`` (a ParallelEnv stepped from the parent, which waits for every worker
  at every step) it is the sum over steps of the slowest worker's step; otherwise (workers
  that collect on their own) the slowest worker's sum;
- ``floor_over_sumo``: ``critical_s / sumo_s``, the ratio an iteration would reach if the
  policy, the plumbing, the resets and the update took no time at all;
- ``pipeline_s``: the rest of the iteration's wall time (policy, plumbing, resets, update).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase


def step_increments(cumulative: torch.Tensor, done: torch.Tensor) -> torch.Tensor:
    """Per-step increments ``[workers, time]`` of a per-episode cumulative reading.

    A step that follows a done step starts a new episode: its increment is its value. A
    batch is taken to start at an episode's start (each iteration resets its workers).
    """
    previous = torch.zeros_like(cumulative)
    previous[:, 1:] = torch.where(done[:, :-1], torch.zeros_like(cumulative[:, :-1]), cumulative[:, :-1])
    return cumulative - previous


def iteration_timing(batch: TensorDictBase, collect_s: float, update_s: float, per_step_sync: bool) -> dict:
    """The timing record of one iteration from its batch ``[workers, time]`` (see the module)."""
    if batch.ndim != 2:
        raise ValueError(f"a batch of shape {tuple(batch.shape)}: expected [workers, time]")
    done = batch["next", "done"].reshape(batch.shape)
    sumo = step_increments(batch["next", "sumo_wall_s"].reshape(batch.shape).double(), done)
    readings = step_increments(batch["next", "readings_wall_s"].reshape(batch.shape).double(), done)
    workers = batch.shape[0]
    worker = sumo + readings
    critical = worker.max(0).values.sum() if per_step_sync else worker.sum(1).max()
    wall = collect_s + update_s
    sumo_s, readings_s = float(sumo.sum()) / workers, float(readings.sum()) / workers
    critical_s = float(critical)
    nan = float("nan")
    return {
        "collect_s": collect_s,
        "update_s": update_s,
        "steps_per_s": batch.numel() / wall,
        "sumo_s": sumo_s,
        "readings_s": readings_s,
        "critical_s": critical_s,
        "pipeline_s": wall - critical_s,
        # SUMO runs in the workers in parallel: a worker's SUMO time against the wall time
        "share_outside_sumo": 1.0 - sumo_s / wall,
        # the iteration's wall time against its episodes' SUMO time (issue 14's target: <= 1.3)
        "iteration_over_sumo": wall / sumo_s if sumo_s > 0 else nan,
        "readings_over_sumo": readings_s / sumo_s if sumo_s > 0 else nan,
        "floor_over_sumo": critical_s / sumo_s if sumo_s > 0 else nan,
    }
