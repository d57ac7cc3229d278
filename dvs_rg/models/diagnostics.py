"""Whether a network can still respond to its input: the saturation of its hidden units.

A tanh unit at |h| > 0.99 passes almost no gradient and no change of its input; a network
whose units all sit there posts the same action whatever the traffic (issue 35: every unit
of ``rg_seed1``'s second hidden layer had |h| > 0.99). :func:`saturation` measures, on a
batch, each activation layer's share of saturated (unit, sample) pairs and its share of dead
units (saturated on every sample), so that a run logs them beside its losses.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch import nn

from dvs_rg.models.graph import GraphStateEncoder

#: |h| above which a tanh unit is saturated (a sigmoid's |2h - 1|); a ReLU unit is at 0.
SATURATED = 0.99
#: The layers measured: the activations, and the graph encoder (its output is a sigmoid).
ACTIVATIONS = (nn.Tanh, nn.Sigmoid, nn.ReLU, GraphStateEncoder)


def saturated(module: nn.Module, h: torch.Tensor) -> torch.Tensor:
    """Which entries of ``module``'s output ``h`` are saturated (booleans, the shape of ``h``)."""
    if isinstance(module, nn.ReLU):
        return h <= 0
    if isinstance(module, (nn.Sigmoid, GraphStateEncoder)):
        h = 2 * h - 1
    return h.abs() > SATURATED


def saturation(network: nn.Module, batch: TensorDictBase) -> dict[str, float]:
    """``saturation_layer{k}`` (the share of saturated unit-sample pairs) and
    ``dead_units_layer{k}`` (the share of units saturated on every sample) of each activation
    layer ``k`` of ``network`` (in the order of ``modules()``), from one forward pass on ``batch``
    (a deterministic module: an actor's parameter module, so that no noise is drawn)."""
    layers = [m for m in network.modules() if isinstance(m, ACTIVATIONS)]
    outputs: dict[int, torch.Tensor] = {}
    hooks = [
        m.register_forward_hook(lambda mod, _, out, k=k: outputs.__setitem__(k, saturated(mod, out.detach())))
        for k, m in enumerate(layers)
    ]
    try:
        with torch.no_grad():
            network(batch.copy())
    finally:
        for hook in hooks:
            hook.remove()
    stats: dict[str, float] = {}
    for k, flags in sorted(outputs.items()):
        units = flags.reshape(-1, flags.shape[-1])
        stats[f"saturation_layer{k}"] = float(units.float().mean())
        stats[f"dead_units_layer{k}"] = float(units.all(0).float().mean())
    return stats
