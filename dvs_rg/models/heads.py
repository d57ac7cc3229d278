"""MLP heads: a plain builder for the flat state and graph encoder → flatten → MLP."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from dvs_rg.errors import check
from dvs_rg.models.graph import GraphStateEncoder


def mlp(
    in_features: int,
    out_features: int,
    hidden: Sequence[int],
    activation: type[nn.Module] = nn.Tanh,
) -> nn.Sequential:
    """``Linear → activation`` per hidden width, then a final ``Linear`` (no output activation)."""
    widths = [in_features, *hidden]
    check(all(w > 0 for w in [*widths, out_features]), "mlp widths", [*widths, out_features], "all > 0")
    layers: list[nn.Module] = []
    for a, b in zip(widths[:-1], widths[1:], strict=True):
        layers += [nn.Linear(a, b), activation()]
    layers.append(nn.Linear(widths[-1], out_features))
    return nn.Sequential(*layers)


class GraphMLP(nn.Module):
    """``V [..., N, F]`` → encoder ``[..., N, D]`` → flatten ``[..., N * D]`` → MLP → ``[..., out]``."""

    def __init__(
        self,
        encoder: GraphStateEncoder,
        hidden: Sequence[int],
        out_features: int,
        activation: type[nn.Module] = nn.Tanh,
    ) -> None:
        super().__init__()
        check(not encoder.flatten, "encoder.flatten", True, "False (GraphMLP flattens itself)")
        self.encoder = encoder
        self.head = mlp(encoder.flat_features, out_features, hidden, activation)

    def forward(self, nodes: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(nodes).flatten(-2))
