"""Graph state encoder, MLP heads and the actor/critic builder (no SUMO)."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.data import Bounded, Unbounded

from dvs_rg.core.errors import ConfigError
from dvs_rg.models.graph import GraphStateEncoder
from dvs_rg.models.heads import GraphMLP, mlp
from dvs_rg.models.policy import make_actor_critic

V_MIN, V_MAX = 12.88, 30.76
SPEC = Bounded(low=V_MIN, high=V_MAX, shape=(5,))
#: lane 0 → 1 → 2, lanes 1 and 2 are also lateral neighbours (symmetric); lane 3 is isolated.
CHAIN = torch.tensor(
    [
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
    ]
)


def random_graph(n: int, seed: int = 0, p: float = 0.3) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    e = (torch.rand(n, n, generator=g) < p).float()
    e.fill_diagonal_(0)
    return e


def identity_encoder(adjacency: torch.Tensor, **kwargs) -> GraphStateEncoder:
    enc = GraphStateEncoder(adjacency, 2, 2, **kwargs)
    with torch.no_grad():
        enc.linear.weight.copy_(torch.eye(2))
    return enc


@pytest.mark.parametrize("n", [1, 4, 22, 37])
def test_encoder_shapes_for_batched_inputs_and_any_n(n: int) -> None:
    enc = GraphStateEncoder(random_graph(n), in_features=2, out_features=6)
    nodes = torch.rand(3, 5, n, 2)
    assert enc(nodes).shape == (3, 5, n, 6)
    assert enc(nodes[0, 0]).shape == (n, 6)
    flat = GraphStateEncoder(random_graph(n), 2, 6, flatten=True)
    assert flat(nodes).shape == (3, 5, n * 6)
    assert flat.flat_features == n * 6


def test_encoder_matches_sigmoid_of_e_v_wt_on_a_hand_case() -> None:
    nodes = torch.tensor([[0.1, 1.0], [0.2, 2.0], [0.3, 3.0], [0.4, 4.0]])
    out = identity_encoder(CHAIN)(nodes)
    # row i sums the lanes j with e_ij = 1: lane 0 ← lane 1, lane 1 ← lane 2, lane 2 ← lane 1, lane 3 ← none
    expected = torch.sigmoid(torch.stack([nodes[1], nodes[2], nodes[1], torch.zeros(2)]))
    torch.testing.assert_close(out, expected)
    w = torch.randn(3, 2)
    enc = GraphStateEncoder(CHAIN, 2, 3)
    with torch.no_grad():
        enc.linear.weight.copy_(w)
    torch.testing.assert_close(enc(nodes), torch.sigmoid(CHAIN @ nodes @ w.T))


def test_self_loops_and_degree_normalisation() -> None:
    nodes = torch.tensor([[0.1, 1.0], [0.2, 2.0], [0.3, 3.0], [0.4, 4.0]])
    looped = identity_encoder(CHAIN, self_loops=True)(nodes)
    torch.testing.assert_close(looped[0], torch.sigmoid(nodes[0] + nodes[1]))
    torch.testing.assert_close(looped[3], torch.sigmoid(nodes[3]))
    two = torch.tensor([[0.0, 1.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    v3 = nodes[:3]
    mean = identity_encoder(two, normalize=True)(v3)
    torch.testing.assert_close(mean[0], torch.sigmoid((v3[1] + v3[2]) / 2))
    torch.testing.assert_close(mean[1], torch.sigmoid(v3[0]))
    torch.testing.assert_close(mean[2], torch.full((2,), 0.5))  # degree 0 stays 0 → sigmoid(0)
    both = identity_encoder(two, self_loops=True, normalize=True)(v3)
    torch.testing.assert_close(both[0], torch.sigmoid(v3.sum(0) / 3))
    torch.testing.assert_close(both[2], torch.sigmoid(v3[2]))


@pytest.mark.parametrize("self_loops", [False, True])
def test_a_lane_output_depends_on_its_neighbours_only(self_loops: bool) -> None:
    n = 22
    e = random_graph(n, seed=3)
    torch.manual_seed(0)
    enc = GraphStateEncoder(e, 2, 4, self_loops=self_loops)
    nodes = torch.rand(2, n, 2)
    base = enc(nodes)
    for k in range(n):
        bumped = nodes.clone()
        bumped[:, k] += torch.tensor([0.3, -0.7])
        changed = (enc(bumped) != base).any(-1).any(0)
        expected = e[:, k] > 0
        if self_loops:
            expected[k] = True
        assert torch.equal(changed, expected), f"lane {k}"


def test_gradient_reaches_w_and_bias() -> None:
    enc = GraphStateEncoder(random_graph(6), 2, 3, bias=True, flatten=True)
    enc(torch.rand(4, 6, 2)).square().sum().backward()
    assert enc.linear.weight.grad is not None and enc.linear.weight.grad.abs().sum() > 0
    assert enc.linear.bias.grad is not None and enc.linear.bias.grad.abs().sum() > 0
    assert GraphStateEncoder(CHAIN).linear.bias is None  # bias off by default; D defaults to F


def test_adjacency_is_a_fixed_buffer() -> None:
    enc = GraphStateEncoder(CHAIN.numpy(), self_loops=True)
    assert "adjacency" in enc.state_dict()
    assert all(p is not enc.adjacency for p in enc.parameters())
    assert not enc.adjacency.requires_grad
    torch.testing.assert_close(enc.adjacency, CHAIN + torch.eye(4))
    chain = CHAIN.clone()
    GraphStateEncoder(chain, self_loops=True, normalize=True)
    assert torch.equal(chain, CHAIN)  # the caller's matrix is not modified
    assert enc.double()(torch.rand(4, 2, dtype=torch.float64)).dtype == torch.float64  # E follows .double()


@pytest.mark.parametrize(
    "adjacency",
    [torch.zeros(3, 4), torch.eye(3), -random_graph(4), torch.full((2, 2), float("nan"))],
    ids=["not-square", "diagonal", "negative", "nan"],
)
def test_bad_adjacency_is_refused(adjacency: torch.Tensor) -> None:
    with pytest.raises(ConfigError):
        GraphStateEncoder(adjacency)


def test_wrong_node_shape_is_refused() -> None:
    enc = GraphStateEncoder(random_graph(5))
    with pytest.raises(ValueError, match=r"\[\.\.\., 5, 2\]"):
        enc(torch.rand(3, 4, 2))
    with pytest.raises(ValueError):
        enc(torch.rand(3, 5, 3))


def test_mlp_builder() -> None:
    net = mlp(44, 10, [64, 32], activation=nn.ReLU)
    linears = [m for m in net if isinstance(m, nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(44, 64), (64, 32), (32, 10)]
    assert sum(isinstance(m, nn.ReLU) for m in net) == 2
    assert isinstance(net[-1], nn.Linear)  # no output activation
    assert net(torch.rand(3, 7, 44)).shape == (3, 7, 10)
    assert len(mlp(4, 2, [])) == 1
    with pytest.raises(ConfigError):
        mlp(4, 2, [0])


def test_graph_mlp_chains_encoder_flatten_and_head() -> None:
    enc = GraphStateEncoder(random_graph(22), 2, 3)
    net = GraphMLP(enc, [16], out_features=10)
    nodes = torch.rand(4, 6, 22, 2)
    out = net(nodes)
    assert out.shape == (4, 6, 10)
    torch.testing.assert_close(out, net.head(enc(nodes).reshape(4, 6, 66)))
    out.sum().backward()
    assert enc.linear.weight.grad.abs().sum() > 0
    with pytest.raises(ConfigError):
        GraphMLP(GraphStateEncoder(random_graph(22), flatten=True), [16], 10)


def graph_backbones(n: int = 22) -> tuple[nn.Module, nn.Module]:
    return (
        GraphMLP(GraphStateEncoder(random_graph(n), 2, 4), [32], 10),
        GraphMLP(GraphStateEncoder(random_graph(n), 2, 4), [32], 1),
    )


@pytest.mark.parametrize(
    ("in_key", "shape"),
    [("lane_nodes", (22, 2)), ("observation", (44,))],
)
@pytest.mark.parametrize("state_independent_scale", [False, True])
def test_actor_critic_samples_bounded_actions(
    in_key: str, shape: tuple[int, ...], state_independent_scale: bool
) -> None:
    torch.manual_seed(0)
    act_out = 5 if state_independent_scale else 10
    if in_key == "lane_nodes":
        enc = GraphStateEncoder(random_graph(22), 2, 4)
        backbones = (GraphMLP(enc, [32], act_out), graph_backbones()[1])
    else:
        backbones = (mlp(44, act_out, [32]), mlp(44, 1, [32]))
    actor, critic = make_actor_critic(
        *backbones, in_key, SPEC, state_independent_scale=state_independent_scale
    )
    # scale the input up so that tanh saturates for some samples: the bounds must still hold
    td = TensorDict({in_key: 20 * torch.randn(64, 3, *shape)}, [64, 3])
    with torch.no_grad():
        out = critic(actor(td))
    for key in ("action", "action_log_prob", "loc", "scale", "state_value"):
        assert key in out
    action = out["action"]
    assert action.shape == (64, 3, 5)
    assert ((action >= V_MIN) & (action <= V_MAX)).all()
    assert action.std() > 0  # sampled, not the mode
    assert out["action_log_prob"].shape == (64, 3)
    assert (out["scale"] > 0).all()
    assert out["state_value"].shape == (64, 3, 1)
    with torch.no_grad():
        dist = actor.get_dist(td.copy())
    assert dist.low.tolist() == pytest.approx([V_MIN] * 5)
    assert dist.high.tolist() == pytest.approx([V_MAX] * 5)


def test_actor_log_prob_is_that_of_the_stored_action() -> None:
    torch.manual_seed(1)
    actor, _ = make_actor_critic(mlp(44, 10, [16]), mlp(44, 1, [16]), "observation", SPEC)
    td = TensorDict({"observation": torch.randn(32, 44)}, [32])
    with torch.no_grad():
        out = actor(td)
        lp = actor.get_dist(out.copy()).log_prob(out["action"])
    torch.testing.assert_close(lp, out["action_log_prob"], rtol=1e-3, atol=1e-3)


def test_actor_critic_refuses_an_unbounded_spec() -> None:
    with pytest.raises(ConfigError):
        make_actor_critic(mlp(44, 10, []), mlp(44, 1, []), "observation", Unbounded(shape=(5,)))
