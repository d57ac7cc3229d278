"""The controllers that do not learn, in one registry.

Each :class:`ControllerSpec` says what ``algo.name`` selects it, which section of the run's
config holds its settings, how it is built on a scenario's layout and action range, and the
named variants that the command lines offer (``evaluate --controller``, ``replay NAME``, the
headroom study's rows). Adding a controller is three things: its module (the builder, its
settings class and the ``algo`` schema that adds them to
:class:`~dvs_rg.config.algo_configs.ControllerConfig`; the shipped ones keep theirs in
:mod:`~dvs_rg.config.controller_settings`, which loads no torch), its entry here (or one
:func:`register` call) and ``conf/algo/NAME.yaml``. The schemas (``algo_schemas``), the
``algo`` group, ``evaluate --controller``, ``replay`` and the headroom study read this
registry when asked (tests/test_planted_controller.py plants one from outside the package).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

from dvs_rg.config.algo_configs import AlgoConfig, ControllerConfig
from dvs_rg.config.controller_settings import (
    MtfcConfig,
    MtfcSchema,
    RuleConfig,
    RuleSchema,
    SwitchConfig,
    SwitchSchema,
    mtfc_search_space,
    mtfc_settings,
    switch_search_space,
    switch_settings,
)


@dataclass(frozen=True)
class HeadroomRow:
    """A named variant as a row of the headroom study (and of its table and figure)."""

    #: How the results table heads its column.
    label: str
    #: ``space(v_min, v_max, lanes, config) -> (box, start)``: the settings the study tunes on
    #: the validation seeds, from the variant's own; None: run with its settings as they are.
    space: Callable[..., tuple[dict, dict]] | None = None
    #: ``settings(point, lanes) -> dict``: the variant's settings at a point of the box.
    settings: Callable[[dict, int], dict] | None = None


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
    #: Where its builder lives, ``"module:name"`` (imported when a controller is built, so a
    #: config loads no torch): ``builder(layout, v_min, v_max, config)`` is its policy; None:
    #: no control (every lane at v_max).
    build: str | None = None
    #: Named variants and their settings (a function of no argument giving the config).
    variants: dict[str, Callable[[], Any]] = field(default_factory=dict)
    #: The variants the headroom study scores as feedback rows, in its order.
    headroom: dict[str, HeadroomRow] = field(default_factory=dict)

    def builder(self) -> Callable[..., Any]:
        """Its builder, imported from :attr:`build` (a controller that posts limits)."""
        module, _, name = self.build.partition(":")
        return getattr(importlib.import_module(module), name)


_MTFC_ROW = {"space": mtfc_search_space, "settings": mtfc_settings}
CONTROLLERS: dict[str, ControllerSpec] = {
    "no_vsl": ControllerSpec("no_vsl", "No-VSL", variants={"no_vsl": lambda: None}),
    "rule": ControllerSpec(
        "rule", "DVS-Rule", RuleSchema, RuleConfig, "dvs_rg.algorithms.rule:RuleController", {"rule": RuleConfig},
        {"rule": HeadroomRow("DVS-Rule")},
    ),  # fmt: skip
    "mtfc": ControllerSpec(
        "mtfc", "MTFC", MtfcSchema, MtfcConfig, "dvs_rg.algorithms.mtfc:MtfcController",
        {"mtfc": MtfcConfig, "mtfc_uniform": MtfcConfig, "mtfc_lanes": lambda: MtfcConfig(variant="lanes")},
        {"mtfc_uniform": HeadroomRow("MTFC uniform", **_MTFC_ROW), "mtfc_lanes": HeadroomRow("MTFC lanes", **_MTFC_ROW)},
    ),  # fmt: skip
    "switch": ControllerSpec(
        "switch", "Switch", SwitchSchema, SwitchConfig, "dvs_rg.algorithms.switch:SwitchController",
        {"switch": SwitchConfig}, {"switch": HeadroomRow("Switch", switch_search_space, switch_settings)},
    ),  # fmt: skip
}
#: Every named variant: ``{variant: (controller, config factory)}``.
VARIANTS: dict[str, tuple[str, Callable[[], Any]]] = {
    variant: (spec.name, make) for spec in CONTROLLERS.values() for variant, make in spec.variants.items()
}


def headroom_rows() -> dict[str, HeadroomRow]:
    """Every controller's headroom rows, ``{variant: row}``, in the registry's order (the
    order the study runs them and its tables and figure show them)."""
    return {variant: row for spec in CONTROLLERS.values() for variant, row in spec.headroom.items()}


def register(spec: ControllerSpec) -> None:
    """Add (or replace) a controller and its named variants: the one line a new controller
    needs beside its module and its YAML."""
    CONTROLLERS[spec.name] = spec
    for variant in [v for v, (name, _) in VARIANTS.items() if name == spec.name]:
        del VARIANTS[variant]
    VARIANTS.update({variant: (spec.name, make) for variant, make in spec.variants.items()})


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
