"""Graph state encoder of paper Eq. 19-20: ``H' = sigmoid(E · V · Wᵀ)``."""

from __future__ import annotations

import torch
from torch import nn

from dvs_rg.core.errors import check


class GraphStateEncoder(nn.Module):
    """One round of message passing over the fixed lane graph, then a sigmoid.

    Dimensions (``N`` lanes, ``F`` node features, ``D`` output features per lane):

    - ``V``  ``[..., N, F]``: lane-node features, ``F = 2`` (occupancy, normalised speed);
    - ``E``  ``[N, N]``: fixed adjacency, a buffer; ``e_ij = 1`` when lane i is upstream of
      (feeds) lane j or i, j are lateral neighbours; zero diagonal (paper Eq. 17: i ≠ j);
    - ``W``  ``[D, F]``: the learnable weight, an ``nn.Linear(F, D)``;
    - ``H' = sigmoid(E · V · Wᵀ (+ b))``  ``[..., N, D]``, or ``[..., N * D]`` with ``flatten``.

    The paper prints ``H = V × E × Wᵀ`` (Eq. 19), which does not type-check for ``V [N, F]``
    and ``E [N, N]``; the working order is ``E · V · Wᵀ``: row i of ``E · V`` sums the features
    of the lanes j with ``e_ij = 1``, so with the paper's E lane i hears its downstream lanes
    and its lateral neighbours (pass ``E.T`` to hear upstream lanes instead). Lane i's own
    features enter only with ``self_loops`` (E + I). ``normalize`` divides each row by its
    degree (a mean instead of a sum); a row of degree 0 stays 0. The bias, when enabled, is
    added after aggregation.

    Args:
        adjacency: ``[N, N]`` non-negative weights with a zero diagonal (any array-like).
        in_features: ``F``.
        out_features: ``D``; defaults to ``F`` (a square W, H' the shape of V).
        bias: give the linear map a bias.
        self_loops: aggregate over ``E + I``.
        normalize: row-normalise the (self-looped) adjacency by degree.
        flatten: return ``[..., N * D]`` for an MLP head.
    """

    adjacency: torch.Tensor

    def __init__(
        self,
        adjacency: torch.Tensor,
        in_features: int = 2,
        out_features: int | None = None,
        *,
        bias: bool = False,
        self_loops: bool = False,
        normalize: bool = False,
        flatten: bool = False,
    ) -> None:
        super().__init__()
        e = torch.as_tensor(adjacency, dtype=torch.float32).clone()
        check(e.ndim == 2 and e.shape[0] == e.shape[1], "adjacency.shape", tuple(e.shape), "square [N, N]")
        check(
            bool(torch.isfinite(e).all() and (e >= 0).all()), "adjacency", e.tolist(), "finite, non-negative"
        )
        check(
            bool((e.diagonal() == 0).all()),
            "adjacency.diagonal",
            e.diagonal().tolist(),
            "zeros (use self_loops=True for a lane to see itself)",
        )
        check(in_features > 0, "in_features", in_features, "> 0")
        out_features = in_features if out_features is None else out_features
        check(out_features > 0, "out_features", out_features, "> 0")
        if self_loops:
            e = e + torch.eye(e.shape[0])
        if normalize:
            e = e / e.sum(-1, keepdim=True).clamp_min(torch.finfo(e.dtype).tiny)  # a 0 row stays 0
        self.register_buffer("adjacency", e)
        self.linear = nn.Linear(in_features, out_features, bias=bias)
        self.self_loops = self_loops
        self.normalize = normalize
        self.flatten = flatten

    @property
    def num_nodes(self) -> int:
        return self.adjacency.shape[0]

    @property
    def in_features(self) -> int:
        return self.linear.in_features

    @property
    def out_features(self) -> int:
        """Features per lane, ``D``."""
        return self.linear.out_features

    @property
    def flat_features(self) -> int:
        """``N * D``, the width of the flattened output."""
        return self.num_nodes * self.out_features

    def forward(self, nodes: torch.Tensor) -> torch.Tensor:
        """``nodes`` ``[..., N, F]`` → ``[..., N, D]`` (``[..., N * D]`` with ``flatten``)."""
        if nodes.shape[-2:] != (self.num_nodes, self.in_features):
            raise ValueError(
                f"lane nodes have shape {tuple(nodes.shape)}; expected [..., {self.num_nodes}, {self.in_features}]"
            )
        h = torch.sigmoid(self.linear(torch.matmul(self.adjacency, nodes)))
        return h.flatten(-2) if self.flatten else h

    def extra_repr(self) -> str:
        return f"num_nodes={self.num_nodes}, self_loops={self.self_loops}, normalize={self.normalize}, flatten={self.flatten}"
