"""The switching feedback reference on planted reading traces: it switches where its
thresholds, hysteresis and hold say; a new episode starts it off; it runs in SUMO, and
the commands that run MTFC run it."""

from __future__ import annotations

import pickle

import pytest
import torch
from tensordict import TensorDict

from dvs_rg.algorithms.switch import SwitchController
from dvs_rg.config.controller_settings import SwitchConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.layout import read_layout
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")

V_MIN, V_MAX = 12.88, 30.76
PLAN = [14.0, 15.0, 16.0, 17.0, 18.0]


@pytest.fixture(scope="module")
def layout(net_file):
    return read_layout(MERGE, net_file)


def _run(controller, layout, trace: list[float], reading: str = "occupancy") -> list[bool]:
    """Whether the plan is posted after each reading of ``trace`` (every lane at the value)."""
    on = []
    for k, value in enumerate(trace):
        occ = torch.full((layout.num_lanes,), value if reading == "occupancy" else 0.1)
        speed = torch.full((layout.num_lanes,), value if reading == "speed" else 25.0)
        limits = controller.limits(occ, speed, torch.tensor([3000 + 30 * k]))
        assert torch.equal(limits, torch.tensor(PLAN)) or torch.equal(limits, torch.full((5,), V_MAX))
        on.append(bool(limits[0] < V_MAX))
    return on


def test_it_switches_on_at_the_threshold_and_off_only_below_the_hysteresis(layout):
    # one watched lane (the on-ramp's): its reading is exactly the planted value
    c = SwitchController(layout, V_MIN, V_MAX, SwitchConfig(on=0.08, off=0.05, min_hold=1, plan=PLAN, areas=["RI"]))
    trace = [0.02, 0.079, 0.08, 0.07, 0.06, 0.051, 0.05, 0.07, 0.079, 0.09, 0.04]
    assert _run(c, layout, trace) == [False, False, True, True, True, True, False, False, False, True, False]


def test_the_hold_keeps_a_switch_for_min_hold_intervals(layout):
    c = SwitchController(layout, V_MIN, V_MAX, SwitchConfig(on=0.08, off=0.05, min_hold=3, plan=PLAN))
    trace = [0.1, 0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.0]
    # on at 0, held through 1-2 though the road is empty, off at 3; the 0.2 at 4-5 waits out
    # the hold, on at 6, and held at 7
    assert _run(c, layout, trace) == [True, True, True, False, False, False, True, True]


def test_speed_switches_on_below_its_threshold(layout):
    c = SwitchController(layout, V_MIN, V_MAX, SwitchConfig(reading="speed", on=15.0, off=22.0, min_hold=1, plan=PLAN))
    assert _run(c, layout, [25.0, 15.0, 20.0, 22.0, 14.0], "speed") == [False, True, True, False, True]


def test_a_new_episode_starts_off_and_missing_readings_hold(layout):
    c = SwitchController(layout, V_MIN, V_MAX, SwitchConfig(on=0.08, off=0.05, min_hold=1, plan=PLAN))
    occ = torch.full((layout.num_lanes,), 0.2)
    assert c.limits(occ, occ, torch.tensor([3030]))[0] < V_MAX
    assert c.limits(torch.full_like(occ, torch.nan), occ, torch.tensor([3060]))[0] < V_MAX  # NaN: held on
    assert c.limits(torch.zeros_like(occ), occ, torch.tensor([3030]))[0] == V_MAX  # a reset, and empty
    # the batched policy interface: each environment its own state; it pickles
    td = TensorDict({"lane_occupancy": torch.stack([occ, torch.zeros_like(occ)]),
                     "lane_speed": torch.zeros(2, layout.num_lanes), "time": torch.tensor([[3030], [3030]])}, [2])  # fmt: skip
    out = pickle.loads(pickle.dumps(c))(td)["action"]
    assert out.shape == (2, 5) and out[0, 0] < V_MAX and out[1, 0] == V_MAX


def test_the_watched_areas_choose_the_reading(layout):
    c = SwitchController(layout, V_MIN, V_MAX, SwitchConfig(on=0.08, off=0.05, min_hold=1, plan=PLAN, areas=["MA"]))
    occ = torch.zeros(layout.num_lanes)
    occ[layout.area_indices("MA")] = 0.2
    assert c.limits(occ, occ, torch.tensor([3030]))[0] < V_MAX


@pytest.mark.parametrize(
    ("values", "named"),
    [({"reading": "flow"}, "reading"), ({"on": 0.05, "off": 0.06}, "off"), ({"min_hold": 0}, "min_hold"),
     ({"reading": "speed", "on": 20.0, "off": 18.0}, "off"), ({"plan": []}, "plan")],
)  # fmt: skip
def test_bad_settings_are_named(values, named):
    with pytest.raises(ConfigError, match=named):
        SwitchConfig(**values)


def test_a_plan_of_the_wrong_length_or_range_and_unknown_areas_are_named(layout):
    for config, named in ((SwitchConfig(plan=[14.0]), "plan"), (SwitchConfig(plan=[40.0] * 5), "plan"),
                          (SwitchConfig(areas=["XX"]), "areas")):  # fmt: skip
        with pytest.raises(ConfigError, match=named):
            SwitchController(layout, V_MIN, V_MAX, config)


def test_the_switch_runs_in_sumo_through_the_registry(short_config):
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import variant_policy
    from dvs_rg.rollout.runner import run_episodes

    # a threshold that any traffic crosses: the plan from the first interval on
    factory = variant_policy("switch", on=0.001, off=0.0, plan=PLAN)
    row_on, = run_episodes(factory, EnvConfig(sim=short_config), [20001])
    row_off, = run_episodes(variant_policy("switch", on=1.0, off=0.99, plan=PLAN), EnvConfig(sim=short_config),
                            [20001])  # fmt: skip
    row_none, = run_episodes(None, EnvConfig(sim=short_config), [20001])
    assert row_off == row_none  # never on: No-VSL's episode
    assert row_on["tts_system"] != row_none["tts_system"]


def test_a_smoke_run_of_the_switch_keeps_its_settings_for_evaluation_and_replay(tmp_path):
    from dvs_rg.evaluation.methods import load_policy_method, load_run
    from tests.inprocess import train_here

    out = train_here(tmp_path / "switch", "+experiment=switch", "smoke=true", "logger.progress=false",
                     "algo.on=0.08", "algo.off=0.05", f"algo.plan=[{','.join(str(v) for v in PLAN)}]")  # fmt: skip
    expected = ("switch", SwitchConfig(on=0.08, off=0.05, plan=PLAN))
    assert load_run(out).policy.args == expected
    assert load_policy_method(out / "policy.pt").policy.args == expected
