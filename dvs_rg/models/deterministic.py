"""Deterministic actor and Q-value networks for TD3 and DDPG, on any of the three states."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import ValueOperator

from dvs_rg.core.errors import check
from dvs_rg.models.graph import GraphStateEncoder

ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU}


class BoundedOutput(nn.Module):
    """Maps raw outputs onto ``[low, high]`` with a sigmoid or a tanh (both reach the bounds
    only asymptotically, so every output is finite and inside the range)."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor, squash: str = "tanh") -> None:
        super().__init__()
        check(squash in ("tanh", "sigmoid"), "model.squash", squash, "'tanh' or 'sigmoid'")
        self.squash = squash
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32).clone())
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32).clone())

    def unit(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(x) if self.squash == "sigmoid" else 0.5 * (torch.tanh(x) + 1.0)

    def inverse(self, value: float) -> float:
        """The raw output that maps to ``value`` (a speed inside the range)."""
        low, high = float(self.low.min()), float(self.high.max())
        u = torch.tensor((value - low) / (high - low))
        return float(torch.logit(u) if self.squash == "sigmoid" else torch.atanh(2 * u - 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # the clamp only removes float rounding at a saturated output
        return torch.clamp(self.low + (self.high - self.low) * self.unit(x), self.low, self.high)


class StateFeatures(nn.Module):
    """The state as one vector: the graph encoder flattened, or the flat input unchanged."""

    def __init__(self, encoder: GraphStateEncoder | None, features: int) -> None:
        super().__init__()
        self.encoder = encoder
        self.features = encoder.flat_features if encoder is not None else features

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.encoder(state).flatten(-2) if self.encoder is not None else state


def _mlp(widths: Sequence[int], activation: str) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(widths[:-2], widths[1:-1], strict=True):
        layers += [nn.Linear(a, b), ACTIVATIONS[activation]()]
    layers.append(nn.Linear(widths[-2], widths[-1]))
    return nn.Sequential(*layers)


class ActorNet(nn.Module):
    """state → MLP → limits in ``[low, high]``."""

    def __init__(self, state: StateFeatures, hidden, act_dim: int, activation: str, out: BoundedOutput):
        super().__init__()
        self.state, self.out = state, out
        self.net = _mlp([state.features, *hidden, act_dim], activation)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.out(self.net(self.state(state)))


class QNet(nn.Module):
    """(state, action) → Q. The action enters scaled to [0, 1] by the action range."""

    def __init__(self, state: StateFeatures, hidden, act_dim: int, activation: str, out: BoundedOutput):
        super().__init__()
        self.state = state
        self.register_buffer("low", out.low.clone())
        self.register_buffer("span", (out.high - out.low).clone())
        self.net = _mlp([state.features + act_dim, *hidden, 1], activation)

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        features = self.state(state)
        unit = (action - self.low) / self.span
        return self.net(torch.cat([features, unit], -1))


def make_actor_qvalue(
    in_key: str,
    encoder_factory,
    features: int,
    action_spec,
    hidden: Sequence[int],
    critic_hidden: Sequence[int],
    activation: str,
    squash: str,
    init_limit: float | None,
) -> tuple[TensorDictModule, ValueOperator]:
    """A deterministic actor (writes ``action``) and a Q-value critic (``state_action_value``).

    ``encoder_factory`` builds a graph encoder (None for a flat state of ``features`` inputs);
    actor and critic get one each. With ``init_limit`` the actor starts near that limit on
    every lane, nearly independent of the state.
    """
    act_dim = action_spec.shape[-1]
    low, high = action_spec.space.low, action_spec.space.high
    out = BoundedOutput(low, high, squash)

    def state() -> StateFeatures:
        return StateFeatures(encoder_factory() if encoder_factory else None, features)

    actor_net = ActorNet(state(), hidden, act_dim, activation, out)
    if init_limit is not None:
        lo, hi = float(low.min()), float(high.max())
        check(lo < init_limit < hi, "model.init_limit", init_limit, f"a speed inside ({lo}, {hi}) m/s")
        last = actor_net.net[-1]
        with torch.no_grad():
            last.weight.mul_(0.01)
            last.bias.fill_(out.inverse(init_limit))
    actor = TensorDictModule(actor_net, in_keys=[in_key], out_keys=["action"])
    qnet = QNet(state(), critic_hidden, act_dim, activation, out)
    qvalue = ValueOperator(qnet, in_keys=[in_key, "action"], out_keys=["state_action_value"])
    return actor, qvalue
