"""One loader of the config group files outside a training run: a scenario preset
(``conf/scenario/NAME.yaml``), a sensor-fault profile (``conf/faults/NAME.yaml``), or a YAML
file of either kind, composed by Hydra's compose API, so that a file's defaults list and its
``# @package`` header mean here what they mean in ``python -m dvs_rg.train``."""

from __future__ import annotations

import copy
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.singleton import Singleton
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf

from dvs_rg.core.errors import ConfigError

CONF = Path(__file__).resolve().parents[2] / "conf"
#: Where each group's options sit in a training config.
PACKAGES = {"scenario": "env.sim", "faults": "env.faults"}


def option_path(group: str, name: str, flag: str, kind: str) -> Path:
    """The file of option NAME of ``group`` (``conf/<group>/NAME.yaml``) or a YAML path, or
    an error naming the known options (``flag`` and ``kind`` word it: ``--faults``, profiles)."""
    folder = CONF / group
    path = Path(name) if name.endswith((".yaml", ".yml")) else folder / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.yaml"))
        raise ConfigError(f"{flag} {name!r} is not allowed: known {kind} are {known} (or a .yaml path)")
    return path


def load_option(group: str, path: Path) -> dict:
    """The values that the group file at ``path`` sets, as Hydra composes them (its defaults
    list resolved; a package header or the group's own place in a training config)."""
    path = Path(path).resolve()
    inside = path.parent == (CONF / group).resolve()
    folder, name = (CONF, f"{group}/{path.stem}") if inside else (path.parent, path.stem)
    saved = copy.deepcopy(Singleton._instances.get(GlobalHydra))  # a Hydra app's own state
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(folder), version_base="1.3"):
            cfg = compose(name)
    except HydraException as exc:
        raise ConfigError(f"{path}: {exc}") from None
    finally:
        if saved is not None:
            Singleton._instances[GlobalHydra] = saved
    for package in (PACKAGES[group], group):
        node = OmegaConf.select(cfg, package)
        if isinstance(node, DictConfig):
            cfg = node
            break
    values = OmegaConf.to_container(cfg, resolve=True)
    if not isinstance(values, dict):
        raise ConfigError(f"{path}: expected a mapping of {group} settings, not {values!r}")
    return values
