"""MLP heads: a plain builder for the flat state and graph encoder → flatten → MLP."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from dvs_rg.core.errors import check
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


class WithEpisodeTime(nn.Module):
    """``(x, time)`` → ``head([features(x), (time - begin) / span])``: a network that also
    reads how far the episode has gone (a critic: the time alone explains most of the value
    of a finite episode). ``encoder`` (optional) maps ``x`` to features before flattening."""

    def __init__(self, head: nn.Module, begin: float, span: float, encoder: nn.Module | None = None) -> None:
        super().__init__()
        check(span > 0, "episode span", span, "> 0 s")
        self.head = head
        self.encoder = encoder
        self.begin = float(begin)
        self.span = float(span)

    def forward(self, x: torch.Tensor, time: torch.Tensor) -> torch.Tensor:
        if self.encoder is not None:
            x = self.encoder(x).flatten(-2)
        frac = (time.to(x.dtype) - self.begin) / self.span
        return self.head(torch.cat([x, frac.expand(*x.shape[:-1], 1)], -1))


class WithBase(nn.Module):
    """``(x, base)`` → ``head([features(x), base in half ranges of [low, high]])``: an actor
    that also reads the limits its base controller posts (``model.actor_base``). ``encoder``
    (optional) maps ``x`` to features before flattening; it is registered before ``head``,
    so that the last ``Linear`` of this module is the head's output layer."""

    def __init__(self, head: nn.Module, low: torch.Tensor, high: torch.Tensor, encoder: nn.Module | None = None) -> None:
        super().__init__()
        self.encoder = encoder
        self.head = head
        low, high = torch.as_tensor(low, dtype=torch.float32), torch.as_tensor(high, dtype=torch.float32)
        self.register_buffer("middle", (high + low) / 2)
        self.register_buffer("half_range", (high - low) / 2)

    def forward(self, x: torch.Tensor, base: torch.Tensor) -> torch.Tensor:
        if self.encoder is not None:
            x = self.encoder(x).flatten(-2)
        return self.head(torch.cat([x, (base.to(x.dtype) - self.middle) / self.half_range], -1))
