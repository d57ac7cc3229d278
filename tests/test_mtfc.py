"""MTFC's PI law on hand-made lane readings, one short SUMO episode and a smoke training run."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from dvs_rg.algorithms.mtfc import MtfcConfig, MtfcController
from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.layout import read_layout
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")

ROOT = Path(__file__).resolve().parents[1]
V_MIN, V_MAX = 12.88, 30.76


@pytest.fixture(scope="module")
def layout(net_file):
    return read_layout(MERGE, net_file)


def _occupancy(layout, values: dict[str, float], default: float = 0.0) -> torch.Tensor:
    occ = torch.full((layout.num_lanes,), default)
    for lane, value in values.items():
        occ[layout.lane_ids.index(lane)] = value
    return occ


def _merge(layout, value: float) -> torch.Tensor:
    """Every merge-area lane at ``value``, the others empty."""
    return _occupancy(layout, {layout.lane_ids[i]: value for i in layout.merge_indices})


def _run(controller, readings: list[torch.Tensor], start: int = 3000) -> list[torch.Tensor]:
    """The limits of consecutive 30-s intervals of one episode from ``start``."""
    return [controller.limits(o, None, torch.tensor([start + 30 * k])) for k, o in enumerate(readings)]


def test_b_follows_the_velocity_form_pi_law(layout):
    mtfc = MtfcController(layout, V_MIN, V_MAX, MtfcConfig(occupancy_target=0.18, k_p=2.0, k_i=0.5))
    limits = _run(mtfc, [_merge(layout, 0.30), _merge(layout, 0.30), _merge(layout, 0.25)])
    # b1 = 1 + 0.5 (0.18 - 0.30) = 0.94; b2 = 0.88; b3 = 0.88 + 2 (0.30 - 0.25) + 0.5 (0.18 - 0.25)
    for limit, b in zip(limits, (0.94, 0.88, 0.945), strict=True):
        assert limit.tolist() == pytest.approx([V_MIN + b * (V_MAX - V_MIN)] * 5, abs=1e-4)


def test_b_falls_above_the_target_rises_back_below_it_and_stays_in_b_min_1(layout):
    config = MtfcConfig(occupancy_target=0.18, k_p=0.5, k_i=0.5, b_min=0.2)
    mtfc = MtfcController(layout, V_MIN, V_MAX, config)
    high = _run(mtfc, [_merge(layout, 0.40)] * 12)
    signals = [(limit[0].item() - V_MIN) / (V_MAX - V_MIN) for limit in high]
    assert all(b < a for a, b in zip(signals[:8], signals[1:8], strict=False))  # falls while congested
    assert signals[-1] == pytest.approx(0.2)  # held at b_min
    low = _run(mtfc, [_merge(layout, 0.05)] * 12, start=3000 + 30 * 12)
    signals = [(limit[0].item() - V_MIN) / (V_MAX - V_MIN) for limit in low]
    assert all(b > a for a, b in zip(signals[:4], signals[1:4], strict=False))  # recovers
    assert signals[-1] == pytest.approx(1.0)  # back to no restriction, never above
    for limit in high + low:
        assert ((limit >= V_MIN - 1e-4) & (limit <= V_MAX + 1e-4)).all()


def test_a_new_episode_resets_the_state(layout):
    mtfc = MtfcController(layout, V_MIN, V_MAX)
    first = _run(mtfc, [_merge(layout, 0.35)] * 5)
    again = _run(mtfc, [_merge(layout, 0.35)] * 5)  # time goes back to the window's begin
    for a, b in zip(first, again, strict=True):
        assert torch.equal(a, b)
    assert first[-1][0] < first[0][0] < V_MAX


def test_the_lane_variant_meters_the_lane_whose_downstream_occupancy_is_high(layout):
    mtfc = MtfcController(layout, V_MIN, V_MAX, MtfcConfig(variant="lanes"))
    # MA lane 3 is fed by AA lane 2, fed by DSA lane 2 (tests/test_rule.py)
    limits = _run(mtfc, [_occupancy(layout, {"m7_3": 0.40}, default=0.05)] * 3)[-1]
    assert limits[2] < V_MAX
    assert limits[[0, 1, 3, 4]].tolist() == pytest.approx([V_MAX] * 4)


def test_limits_post_in_steps_and_missing_readings_hold_the_state(layout):
    mtfc = MtfcController(layout, V_MIN, V_MAX, MtfcConfig(step=2.2352))
    limits = _run(mtfc, [_merge(layout, 0.35)] * 3)
    for limit in limits:
        k = (limit - V_MIN) / 2.2352
        assert torch.allclose(k, k.round(), atol=1e-4)
    before = mtfc.b.clone()
    mtfc.limits(_merge(layout, math.nan), None, torch.tensor([3090]))
    assert torch.equal(mtfc.b, before)


def test_the_policy_interface_on_a_batch_resets_per_environment_and_pickles(layout):
    mtfc = MtfcController(layout, V_MIN, V_MAX)
    occ = _merge(layout, 0.35).expand(2, -1)
    for t in (3000, 3030, 3060):
        td = TensorDict({"lane_occupancy": occ, "lane_speed": torch.full_like(occ, 20.0),
                         "time": torch.tensor([[t], [t]])}, [2])  # fmt: skip
        mtfc(td)
    assert td["action"].shape == (2, 5) and td["action"].dtype == torch.float32
    copy = pickle.loads(pickle.dumps(mtfc))
    assert torch.equal(copy.b, mtfc.b)
    # environment 0 starts a new episode, environment 1 goes on
    td = TensorDict({"lane_occupancy": occ, "lane_speed": torch.full_like(occ, 20.0),
                     "time": torch.tensor([[3000], [3090]])}, [2])  # fmt: skip
    action = mtfc(td)["action"]
    assert action[0, 0] > action[1, 0]


@pytest.mark.parametrize(
    "key, value",
    [("variant", "both"), ("occupancy_target", 0.0), ("occupancy_target", 1.5), ("k_p", -1.0), ("k_i", 0.0),
     ("b_min", 1.0), ("b_min", -0.1), ("depth", 0), ("step", 0.0), ("areas", [])],
)  # fmt: skip
def test_bad_config_values_are_named(key, value):
    with pytest.raises(ConfigError, match=f"^{key}="):
        MtfcConfig(**{key: value})


def test_unknown_areas_and_a_step_wider_than_the_range_are_named(layout):
    with pytest.raises(ConfigError, match="areas=.*'XX'"):
        MtfcController(layout, V_MIN, V_MAX, MtfcConfig(areas=["MA", "XX"]))
    with pytest.raises(ConfigError, match="step=20.0"):
        MtfcController(layout, V_MIN, V_MAX, MtfcConfig(step=20.0))


class _Recording:
    """A policy factory that keeps every action its policy posts."""

    def __init__(self, factory) -> None:
        self.factory, self.actions = factory, []

    def __call__(self, env):
        policy = self.factory(env)

        def record(td):
            td = policy(td)
            self.actions.append(td["action"].clone())
            return td

        return record


def test_mtfc_runs_a_short_sumo_episode_with_finite_metrics_and_limits_in_range(short_config):
    from dvs_rg.config.metric_registry import COLUMNS
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import mtfc_policy
    from dvs_rg.rollout.runner import run_episodes

    # a low target: the loop restricts from the first interval on
    recording = _Recording(mtfc_policy(MtfcConfig(occupancy_target=0.02)))
    (row,) = run_episodes(recording, EnvConfig(sim=short_config), [20001])
    assert all(math.isfinite(row[k]) for k in COLUMNS)
    actions = torch.stack(recording.actions)
    assert actions.shape == (short_config.steps_per_episode, 5)
    assert ((actions >= short_config.v_min - 1e-4) & (actions <= short_config.v_max + 1e-4)).all()
    assert actions[-1].max() < short_config.v_max


def test_smoke_training_of_mtfc_writes_its_run_and_evaluation_rebuilds_the_controller(tmp_path):
    from dvs_rg.evaluation.methods import load_policy_method, load_run
    from dvs_rg.training.checkpoint import load_checkpoint
    from tests.inprocess import train_here

    out = tmp_path / "mtfc"
    train_here(out, "+experiment=mtfc", "smoke=true", "logger.progress=false", "algo.k_p=1.5")
    state = load_checkpoint(out)
    assert state["config"]["experiment"] == "mtfc" and state["config"]["algo"]["k_p"] == 1.5
    assert "eval" in state["history"][-1]
    assert (out / "config.json").exists() and (out / "history.json").exists()
    name, experiment, policy, _ = load_run(out)
    assert (name, experiment) == ("mtfc_seed0", "mtfc")
    assert policy.args == ("mtfc", MtfcConfig(k_p=1.5))
    # its policy file keeps the settings (under algo), and a version-1 file (a section of
    # the controller's name) still loads with its own
    assert load_policy_method(out / "policy.pt").policy.args == ("mtfc", MtfcConfig(k_p=1.5))
    shipped = load_policy_method(ROOT / "benchmarks/results/policies/mtfc_lanedrop.pt")
    tuned = MtfcConfig(variant="lanes", occupancy_target=0.1417, k_p=2.825, k_i=0.3077, b_min=0.033)
    assert shipped.policy.args == ("mtfc", tuned)
