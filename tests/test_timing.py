"""The split of an iteration's wall time (dvs_rg.training.timing) on a hand-made batch."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dvs_rg.training.timing import iteration_timing, step_increments


def _batch(sumo: list[list[float]], readings: list[list[float]], done: list[list[bool]]) -> TensorDict:
    column = lambda rows, dtype=torch.float32: torch.tensor(rows, dtype=dtype).unsqueeze(-1)  # noqa: E731
    shape = torch.Size([len(sumo), len(sumo[0])])
    next_ = TensorDict(
        {"sumo_wall_s": column(sumo), "readings_wall_s": column(readings), "done": column(done, torch.bool)},
        batch_size=shape,
    )
    return TensorDict({"next": next_}, batch_size=shape)


def test_increments_restart_after_a_done_step():
    cumulative = torch.tensor([[1.0, 3.0, 2.0, 5.0]])
    done = torch.tensor([[False, True, False, False]])
    assert step_increments(cumulative, done).tolist() == [[1.0, 2.0, 2.0, 3.0]]


def test_the_critical_path_depends_on_how_the_workers_wait():
    # worker 0 is slow first, worker 1 is slow last: each step waits for a different one
    batch = _batch(sumo=[[3.0, 4.0], [1.0, 4.0]], readings=[[1.0, 1.0], [0.0, 2.0]], done=[[False, True]] * 2)
    # per-step increments (SUMO + readings): worker 0 [4, 1], worker 1 [1, 5]
    synced = iteration_timing(batch, collect_s=10.0, update_s=2.0, per_step_sync=True)
    assert synced["sumo_s"] == pytest.approx(4.0)  # (4 + 4) / 2 workers
    assert synced["readings_s"] == pytest.approx(1.5)
    assert synced["critical_s"] == pytest.approx(4.0 + 5.0)
    assert synced["pipeline_s"] == pytest.approx(12.0 - 9.0)
    assert synced["iteration_over_sumo"] == pytest.approx(3.0)
    assert synced["floor_over_sumo"] == pytest.approx(9.0 / 4.0)
    alone = iteration_timing(batch, collect_s=10.0, update_s=2.0, per_step_sync=False)
    assert alone["critical_s"] == pytest.approx(6.0)  # the slower worker's own 1 + 5


def test_a_flat_batch_is_refused():
    flat = _batch([[1.0]], [[0.0]], [[True]]).reshape(-1)
    with pytest.raises(ValueError, match=r"shape \(1,\).*\[workers, time\]"):
        iteration_timing(flat, 1.0, 0.0, per_step_sync=True)
