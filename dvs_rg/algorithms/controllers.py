"""The controllers that do not learn, in one registry.

Each :class:`ControllerSpec` says what ``algo.name`` selects it, which section of the run's
config holds its settings, how it is built on a scenario's layout and action range, and the
named variants that the command lines offer (``evaluate --controller``, ``replay NAME``, the
headroom study's rows). Adding a controller is its module, its entry here, its settings'
field in :class:`~dvs_rg.config.TrainConfig` and an experiment YAML.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from dvs_rg.algorithms.mtfc import MtfcConfig, MtfcController
from dvs_rg.algorithms.rule import RuleConfig, RuleController


@dataclass(frozen=True)
class ControllerSpec:
    """One controller that does not learn."""

    name: str
    #: How tables and messages name it.
    label: str
    #: The run config's section that holds its settings (``rule``, ``mtfc``); None: none.
    config_key: str | None = None
    config_cls: type | None = None
    #: ``build(layout, v_min, v_max, config)``: its policy; None: no control (every lane at v_max).
    build: Callable[..., Any] | None = None
    #: Named variants and their settings (a function of no argument giving the config).
    variants: dict[str, Callable[[], Any]] = field(default_factory=dict)


CONTROLLERS: dict[str, ControllerSpec] = {
    "no_vsl": ControllerSpec("no_vsl", "No-VSL", variants={"no_vsl": lambda: None}),
    "rule": ControllerSpec("rule", "DVS-Rule", "rule", RuleConfig, RuleController, {"rule": RuleConfig}),
    "mtfc": ControllerSpec(
        "mtfc", "MTFC", "mtfc", MtfcConfig, MtfcController,
        {"mtfc": MtfcConfig, "mtfc_uniform": MtfcConfig, "mtfc_lanes": lambda: MtfcConfig(variant="lanes")},
    ),  # fmt: skip
}
#: Every named variant: ``{variant: (controller, config factory)}``.
VARIANTS: dict[str, tuple[str, Callable[[], Any]]] = {
    variant: (spec.name, make) for spec in CONTROLLERS.values() for variant, make in spec.variants.items()
}
