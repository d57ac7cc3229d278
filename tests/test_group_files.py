"""One loader of the group files (presets, fault profiles) on Hydra's compose API."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from dvs_rg.config.group_files import CONF, load_option, option_path
from dvs_rg.config.presets import scenario_preset
from dvs_rg.core.errors import ConfigError
from dvs_rg.evaluation.evaluate import fault_profile


@pytest.mark.parametrize("group", ["scenario", "faults"])
def test_every_shipped_option_loads_what_its_file_says(group):
    # these files have no defaults list: composing one gives exactly its own values
    for path in sorted((CONF / group).glob("*.yaml")):
        assert load_option(group, path) == OmegaConf.to_container(OmegaConf.load(path)), path.name


def test_a_preset_file_inherits_through_its_defaults_list(tmp_path: Path):
    # a user's preset that builds on another one: Hydra's defaults list, as in a training run
    (tmp_path / "base.yaml").write_text("scenario: lanedrop\ndriver: eidm\ndemand_scale: 1.2\n")
    (tmp_path / "mine.yaml").write_text("defaults:\n  - base\n  - _self_\ndemand_scale: 0.9\n")
    label, sim, values = scenario_preset(str(tmp_path / "mine.yaml"))
    assert label == "mine" and values == {"scenario": "lanedrop", "driver": "eidm", "demand_scale": 0.9}
    assert sim.scenario == "lanedrop" and sim.driver == "eidm" and sim.demand_scale == 0.9


def test_a_packaged_copy_of_a_preset_loads_like_the_preset(tmp_path: Path):
    copy = tmp_path / "copy.yaml"
    copy.write_text((CONF / "scenario" / "lanedrop_eidm.yaml").read_text())  # with its @package header
    assert scenario_preset(str(copy))[1] == scenario_preset("lanedrop_eidm")[1]


def test_it_leaves_a_running_hydra_apps_state_alone():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        before = GlobalHydra.instance().hydra
        assert fault_profile("dropout30").rate == 0.3
        assert GlobalHydra.instance().is_initialized() and GlobalHydra.instance().hydra is not None
        assert type(GlobalHydra.instance().hydra) is type(before)
    assert not GlobalHydra.instance().is_initialized()


def test_bad_names_and_files_are_named(tmp_path: Path):
    with pytest.raises(ConfigError, match=r"--faults 'dropout99' is not allowed: known profiles are \['dropout10'"):
        option_path("faults", "dropout99", "--faults", "profiles")
    with pytest.raises(ConfigError, match="scenario 'ring' is not allowed: known presets"):
        scenario_preset("ring")
    bad = tmp_path / "bad.yaml"
    bad.write_text("defaults:\n  - nowhere\n")
    with pytest.raises(ConfigError, match="bad.yaml.*nowhere"):
        scenario_preset(str(bad))
