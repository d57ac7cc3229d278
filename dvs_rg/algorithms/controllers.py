"""The controllers that do not learn, in one registry.

Each :class:`ControllerSpec` says what ``algo.name`` selects it, which section of the run's
config holds its settings, how it is built on a scenario's layout and action range, and the
named variants that the command lines offer (``evaluate --controller``, ``replay NAME``, the
headroom study's rows). Adding a controller is its module, its settings class and the
``algo`` schema that adds them to :class:`~dvs_rg.algo_configs.ControllerConfig` (in
:mod:`~dvs_rg.algorithms.controller_settings`, which loads no torch), its entry here,
``conf/algo/NAME.yaml`` and an experiment YAML.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

from dvs_rg.algo_configs import AlgoConfig, ControllerConfig
from dvs_rg.algorithms.controller_settings import (
    MtfcConfig,
    MtfcSchema,
    RuleConfig,
    RuleSchema,
    SwitchConfig,
    SwitchSchema,
)


@dataclass(frozen=True)
class ControllerSpec:
    """One controller that does not learn."""

    name: str
    #: How tables and messages name it.
    label: str
    #: Its ``algo`` schema (its settings beside a controller's run settings).
    schema: type[ControllerConfig] = ControllerConfig
    #: Its settings (what its builder and its named variants take); None: none.
    config_cls: type | None = None
    #: ``build(layout, v_min, v_max, config)``: its policy; None: no control (every lane at v_max).
    build: Callable[..., Any] | None = None
    #: Named variants and their settings (a function of no argument giving the config).
    variants: dict[str, Callable[[], Any]] = field(default_factory=dict)


def _rule(*args: Any) -> Any:
    from dvs_rg.algorithms.rule import RuleController  # torch loads with a controller, not with a config

    return RuleController(*args)


def _mtfc(*args: Any) -> Any:
    from dvs_rg.algorithms.mtfc import MtfcController

    return MtfcController(*args)


def _switch(*args: Any) -> Any:
    from dvs_rg.algorithms.switch import SwitchController

    return SwitchController(*args)


CONTROLLERS: dict[str, ControllerSpec] = {
    "no_vsl": ControllerSpec("no_vsl", "No-VSL", variants={"no_vsl": lambda: None}),
    "rule": ControllerSpec("rule", "DVS-Rule", RuleSchema, RuleConfig, _rule, {"rule": RuleConfig}),
    "mtfc": ControllerSpec(
        "mtfc", "MTFC", MtfcSchema, MtfcConfig, _mtfc,
        {"mtfc": MtfcConfig, "mtfc_uniform": MtfcConfig, "mtfc_lanes": lambda: MtfcConfig(variant="lanes")},
    ),  # fmt: skip
    "switch": ControllerSpec("switch", "Switch", SwitchSchema, SwitchConfig, _switch, {"switch": SwitchConfig}),
}
#: Every named variant: ``{variant: (controller, config factory)}``.
VARIANTS: dict[str, tuple[str, Callable[[], Any]]] = {
    variant: (spec.name, make) for spec in CONTROLLERS.values() for variant, make in spec.variants.items()
}


def settings(name: str, values: AlgoConfig | dict) -> Any:
    """Controller ``name``'s settings (its ``config_cls``; None where it has none) from its
    ``algo`` config, or from a saved config's section (a dict: its other keys ignored, its
    missing ones the defaults)."""
    cls = CONTROLLERS[name].config_cls
    if cls is None:
        return None
    names = [f.name for f in fields(cls)]
    if isinstance(values, dict):
        return cls(**{k: v for k, v in values.items() if k in names})
    return cls(**{k: getattr(values, k) for k in names})
