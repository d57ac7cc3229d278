"""The scenario family: demand, ramps, vehicle mix and drivers as validated config values,
each with its own cache key; the lane-drop geometry; the Hydra presets."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from dvs_rg.config.schemas import register_configs, to_dataclass
from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.demand import build_demand, route_xml, sample_departures
from dvs_rg.scenario.road import get_scenario
from dvs_rg.scenario.variant import scenario_variant
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.session import SumoSession

LANEDROP, MERGE = get_scenario("lanedrop"), get_scenario("merge")

CONF = Path(__file__).resolve().parents[1] / "conf"


def _counts(spec, seed=3):
    departures = sample_departures(spec, seed)
    return {o.name: sum(d.origin == o.name for d in departures) for o in spec.origins}, departures


def test_the_defaults_are_the_scenario_itself():
    assert SimConfig().spec() == MERGE
    assert build_demand(SimConfig().spec(), 5) == build_demand(MERGE, 5)  # same cache key, same file


def test_demand_and_onramp_scales_scale_the_volumes():
    base, _ = _counts(MERGE)
    scaled, _ = _counts(scenario_variant(MERGE, demand_scale=1.2, onramp_scale=1.5))
    assert scaled["mainline"] / base["mainline"] == pytest.approx(1.2, rel=0.03)
    assert scaled["onramp"] / base["onramp"] == pytest.approx(1.8, rel=0.04)


def test_offramp_share_sets_the_exit_routes_share():
    _, departures = _counts(scenario_variant(MERGE, offramp_share=0.1))
    mainline = [d for d in departures if d.origin == "mainline"]
    share = np.mean([d.route == "M2Off" for d in mainline])
    assert share == pytest.approx(0.1, abs=0.01)


def test_heavy_share_and_driver_change_the_vehicle_types():
    spec = scenario_variant(MERGE, heavy_share=0.5, driver="eidm")
    root = ET.fromstring(route_xml(spec, []))
    probabilities = {t.get("id"): float(t.get("probability")) for t in root.iter("vType")}
    assert probabilities["type1"] + probabilities["type2"] == pytest.approx(0.5)
    assert sum(probabilities.values()) == pytest.approx(1.0)
    assert {t.get("carFollowModel") for t in root.iter("vType")} == {"EIDM"}
    paper = ET.fromstring(route_xml(MERGE, []))
    assert {t.get("carFollowModel") for t in paper.iter("vType")} == {"Krauss", "IDM"}


def test_every_variant_has_its_own_demand_cache_key():
    variants = [MERGE, scenario_variant(MERGE, demand_scale=1.1), scenario_variant(MERGE, heavy_share=0.3),
                scenario_variant(MERGE, driver="eidm"), scenario_variant(MERGE, offramp_share=0.1)]  # fmt: skip
    paths = {build_demand(spec, 5) for spec in variants}
    assert len(paths) == len(variants)


@pytest.mark.parametrize(
    "values, key",
    [
        ({"demand_scale": 0.0}, "demand_scale"),
        ({"onramp_scale": float("nan")}, "onramp_scale"),
        ({"offramp_share": 1.5}, "offramp_share"),
        ({"heavy_share": -0.1}, "heavy_share"),
        ({"driver": "wiedemann"}, "driver"),
        ({"scenario": "lanedrop", "onramp_scale": 1.5}, "onramp_scale"),
        ({"scenario": "lanedrop", "offramp_share": 0.1}, "offramp_share"),
    ],
)
def test_bad_family_values_name_the_key(values, key):
    with pytest.raises(ConfigError, match=key):
        SimConfig(**values)


def test_lanedrop_layout_is_read_from_its_network():
    layout = SumoSession(SimConfig(scenario="lanedrop")).layout
    assert layout.num_lanes == 16 and len(layout.controlled_lanes) == 4
    assert layout.controlled_lanes == ("m5_0", "m5_1", "m5_2", "m5_3")
    e = layout.adjacency()
    index = {lane: i for i, lane in enumerate(layout.lane_ids)}
    assert e[index["m5_3"], index["m6_3"]] == 1 and e[index["m6_3"], index["m7_3"]] == 1
    # the dropped lane has no successor among the state lanes, and none in the network
    assert not any(src == "m7_3" for src, _ in layout.connections)
    assert len(layout.edge_lanes["m8"]) == 3 and LANEDROP.throughput_edges == ("m8",)


def test_lanedrop_episode_runs_and_counts_the_system(short_config):
    from dataclasses import replace

    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.rollout.runner import run_episodes

    sim = replace(short_config, scenario="lanedrop")
    row = run_episodes(None, EnvConfig(sim=sim), [7])[0]
    assert row["trips"] > 0 and row["tts_system"] > 0
    assert row["tst_paper"] <= row["tst"]


@pytest.mark.parametrize("preset", sorted(p.stem for p in (CONF / "scenario").glob("*.yaml")))
def test_every_scenario_preset_composes(preset):
    register_configs()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = to_dataclass(compose("config", overrides=[f"scenario={preset}", "out_dir=/tmp/unused"]))
    assert cfg.env.sim.spec().name == cfg.env.sim.scenario
    if preset == "paper":
        assert cfg.env.sim == SimConfig()


def test_scenario_cli_builds_a_preset(tmp_path, capsys):
    from dvs_rg.scenario.__main__ import main

    assert main(["build", "--preset", "lanedrop_eidm", "--seed", "1", "--out", str(tmp_path)]) == 0
    routes = (tmp_path / "lanedrop.rou.xml").read_text()
    assert 'carFollowModel="EIDM"' in routes and (tmp_path / "lanedrop.net.xml").stat().st_size > 0
    import os

    umask = os.umask(0)
    os.umask(umask)
    for name in ("lanedrop.rou.xml", "lanedrop.net.xml", "lanedrop.sumocfg"):  # as open() would make them
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~umask, name
    with pytest.raises(SystemExit):
        main(["build", "--preset", "ring", "--out", str(tmp_path)])
    assert "known presets are" in capsys.readouterr().err
