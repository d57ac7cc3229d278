"""The scenario presets (``conf/scenario/NAME.yaml``) as simulation configs, with overrides."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

from omegaconf import OmegaConf

from dvs_rg.config.group_files import load_option, option_path
from dvs_rg.core.errors import ConfigError
from dvs_rg.sim.config import SimConfig


def preset_path(name: str) -> Path:
    """The file of preset NAME (``conf/scenario/NAME.yaml``, or a YAML path), or an error
    naming the known presets."""
    return option_path("scenario", name, "scenario", "presets")


def scenario_preset(name: str, overrides: list[str] = ()) -> tuple[str, SimConfig, dict]:
    """The preset ``conf/scenario/NAME.yaml`` (or a YAML path; a road file's path: the road
    with the package's simulation defaults) with ``KEY=VALUE`` overrides: its label (a road
    file's: its road's name), its simulation config and the values it sets."""
    path = preset_path(name)
    road = road_name(path)
    values = {"scenario": str(path.resolve())} if road else load_option("scenario", path)
    allowed = sorted(f.name for f in fields(SimConfig))
    label = road or path.stem
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or key not in allowed:
            raise ConfigError(f"--set {item!r} is not allowed: KEY=VALUE with KEY one of {allowed}")
        values[key] = typed_value(text)
        label += f"@{key}={text}"
    for key in values:
        if key not in allowed:
            raise ConfigError(f"{path}: unknown simulation parameter {key!r}: allowed keys are {allowed}")
    merged = OmegaConf.merge(OmegaConf.structured(SimConfig), values)
    sim: SimConfig = OmegaConf.to_object(merged)
    return label, sim, values


def road_name(path: Path) -> str | None:
    """The road's name where ``path`` is a road file (docs/guide/roads.md), else None."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        return None
    return str(data.get("name", path.stem)) if isinstance(data, dict) and "network" in data else None


def typed_value(text: str):
    """A ``--set`` value as YAML reads it (``30``, ``[600, 1200]``, ``null``)."""
    import yaml

    return yaml.safe_load(text)
