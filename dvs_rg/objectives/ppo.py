"""PPO loss of paper Algorithm 1: clipped surrogate plus an adaptive KL(π_old ‖ π) penalty.

Per sample, with ``r = π(a|s) / π_old(a|s)`` and advantage ``A``::

    loss_objective = -mean(min(r·A, clip(r, 1-ε, 1+ε)·A)) + λ·mean(KL(π_old ‖ π))
    loss_critic    = c_v · [0.5 ·] mean((V(s) - value_target)²)
    loss_entropy   = -c_e · mean(entropy(π))

``clip_epsilon=None`` gives the plain surrogate ``r·A`` (the J_PPO of Algorithm 1); ``use_kl=False`` drops
the penalty (plain clipped PPO); both together give the vanilla policy-gradient surrogate.
λ is a buffer (saved in ``state_dict``) adapted once per iteration by :meth:`update_kl_coef`
from the mean KL of that iteration, never inside ``forward``. Advantages and value targets
come from outside (torchrl's GAE): the loss never computes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule
from torch import distributions as d
from torchrl.objectives import LossModule

from dvs_rg.core.errors import check

#: Where π_old(a|s) comes from: "params" re-scores the stored loc/scale at the stored action
#: (when the batch holds them), "stored" reads the collector's ``action_log_prob``.
OLD_LOG_PROB = ("params", "stored")


def pre_squash(dist: d.Distribution) -> d.Distribution:
    """The base of a (chain of) transformed distribution(s), e.g. the Normal under a TanhNormal."""
    while isinstance(dist, d.TransformedDistribution):
        dist = dist.base_dist
    return dist


def explained_variance(prediction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """``1 - Var(target - prediction) / Var(target)`` over all elements; NaN when Var(target) = 0."""
    var = target.var(correction=0)
    if var == 0:
        return torch.full((), math.nan, dtype=target.dtype, device=target.device)
    return 1 - (target - prediction).var(correction=0) / var


class AdaptiveKLClipPPOLoss(LossModule):
    """Clipped PPO with the adaptive KL penalty of paper Algorithm 1 (see the module docstring).

    The batch carries ``action``, ``action_log_prob``, ``advantage`` and ``value_target`` (keys
    configurable with :meth:`set_keys`) plus, for the KL term, the old distribution's parameters
    (the actor's ``dist_params_keys``, ``loc``/``scale`` for :func:`~dvs_rg.models.policy.make_actor_critic`),
    all stored at collection time. KL(π_old ‖ π) is analytic on the pre-squash distributions:
    a TanhNormal is a Normal pushed through one fixed bijection (tanh, then the affine map onto
    ``[low, high]``), and KL is invariant under a bijection shared by both arguments, so
    ``KL(TanhNormal_old ‖ TanhNormal_new) = Σ_dims KL(Normal_old ‖ Normal_new)``.

    λ rule (:meth:`update_kl_coef`), once per iteration from the mean KL:
    ``λ ← α·λ`` if ``KL > β_high·KL_target``; ``λ ← λ/α`` if ``KL < β_low·KL_target``; else
    unchanged. The paper's Algorithm 1 tests ``β_high`` in both branches (lines 20-23), which
    would leave no dead band and lower λ whenever it is not raised; we read the second test as
    ``β_low``, the rule of Schulman et al. (2017).

    Args:
        actor_network: the probabilistic policy (``get_dist``, ``build_dist_from_params``).
        critic_network: writes ``state_value`` (key ``value``).
        clip_epsilon: ε of the clipped surrogate; ``None`` for the unclipped ``r·A``.
        use_kl: add the λ·KL penalty (and require the old distribution parameters in the batch).
        kl_coef: initial λ.
        adaptive_kl: let :meth:`update_kl_coef` change λ; ``False`` keeps a fixed penalty.
        kl_target, beta_low, beta_high, alpha: the constants of the λ rule.
        entropy_coeff: c_e.
        critic_coeff: c_v.
        half_mse: use ``0.5·mean((V - target)²)`` (CleanRL) instead of ``mean((V - target)²)``
            (torchrl's ``l2``).
        normalize_advantage: standardise the advantage over the (mini)batch.
        samples_mc_entropy: samples of the Monte-Carlo entropy estimate used when the policy has
            no analytic entropy (TanhNormal has none).
        old_log_prob: "params" (default): π_old(a|s) from the stored ``loc``/``scale`` at the
            stored action, exactly as π(a|s) is scored, so the ratio of an unchanged policy is 1
            even where tanh saturates; "stored": the collector's ``action_log_prob``.

    Output (scalars): ``loss_objective``, ``loss_critic``, ``loss_entropy`` (sum them to train), and
    detached diagnostics ``kl`` (mean analytic KL, the input of :meth:`update_kl_coef`, present
    when the old parameters are in the batch), ``kl_approx`` (sample estimate
    ``mean((r - 1) - log r)``), ``clip_fraction`` (share of samples with ``|r - 1| > ε``),
    ``entropy``, ``ratio`` (mean r), ``explained_variance`` and ``kl_coef`` (λ).
    """

    @dataclass
    class _AcceptedKeys:
        """Input keys, settable with ``set_keys``."""

        advantage: str = "advantage"
        value_target: str = "value_target"
        value: str = "state_value"
        action: str = "action"
        sample_log_prob: str = "action_log_prob"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    _schedulable_buffers = frozenset({"entropy_coeff", "critic_coeff", "kl_coef"})

    actor_network: ProbabilisticTensorDictSequential
    critic_network: TensorDictModule
    kl_coef: torch.Tensor
    entropy_coeff: torch.Tensor
    critic_coeff: torch.Tensor

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule,
        *,
        clip_epsilon: float | None,
        use_kl: bool,
        kl_coef: float,
        kl_target: float,
        beta_low: float,
        beta_high: float,
        alpha: float,
        entropy_coeff: float,
        critic_coeff: float,
        normalize_advantage: bool,
        adaptive_kl: bool = True,
        half_mse: bool = False,
        samples_mc_entropy: int = 1,
        old_log_prob: str = "params",
    ) -> None:
        check(clip_epsilon is None or 0 < clip_epsilon < 1, "clip_epsilon", clip_epsilon, "None or in (0, 1)")
        check(old_log_prob in OLD_LOG_PROB, "old_log_prob", old_log_prob, f"one of {OLD_LOG_PROB}")
        self.old_log_prob = old_log_prob
        check(kl_coef >= 0, "kl_coef", kl_coef, ">= 0")
        check(kl_target > 0, "kl_target", kl_target, "> 0")
        check(
            0 < beta_low <= beta_high,
            "beta_low, beta_high",
            (beta_low, beta_high),
            "0 < beta_low <= beta_high",
        )
        check(alpha > 1, "alpha", alpha, "> 1")
        check(entropy_coeff >= 0, "entropy_coeff", entropy_coeff, ">= 0")
        check(critic_coeff >= 0, "critic_coeff", critic_coeff, ">= 0")
        check(samples_mc_entropy >= 1, "samples_mc_entropy", samples_mc_entropy, ">= 1")
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.clip_epsilon = clip_epsilon
        self.use_kl = use_kl
        self.adaptive_kl = adaptive_kl
        self.kl_target = kl_target
        self.beta_low = beta_low
        self.beta_high = beta_high
        self.alpha = alpha
        self.half_mse = half_mse
        self.normalize_advantage = normalize_advantage
        self.samples_mc_entropy = samples_mc_entropy
        self._kl_coef_init = float(kl_coef)
        self.register_buffer("kl_coef", torch.tensor(float(kl_coef)))
        self.register_buffer("entropy_coeff", torch.tensor(float(entropy_coeff)))
        self.register_buffer("critic_coeff", torch.tensor(float(critic_coeff)))

    @property
    def functional(self) -> bool:
        return False

    @property
    def in_keys(self) -> list:
        k = self.tensor_keys
        keys = [*self.actor_network.in_keys, *self.critic_network.in_keys]
        keys += [k.action, k.sample_log_prob, k.advantage, k.value_target]
        if self.use_kl:
            keys += self.actor_network.dist_params_keys
        return list(dict.fromkeys(keys))

    @property
    def out_keys(self) -> list[str]:
        return [
            "loss_objective",
            "loss_critic",
            "loss_entropy",
            "kl",
            "kl_approx",
            "clip_fraction",
            "entropy",
            "ratio",
            "explained_variance",
            "kl_coef",
        ]

    def update_kl_coef(self, mean_kl: float, stopped: bool = False) -> float:
        """Adapt λ from one iteration's mean KL(π_old ‖ π); return the new λ.

        ``stopped``: the iteration's epochs were cut by an early stop on the KL. The stop,
        not the penalty, bounded that step, and the final KL lands near the stop's
        threshold whatever λ is: raising λ then would ratchet it up every iteration
        (issue 20: 0.2 → 3.4 in 25 iterations), so λ is not raised, only lowered."""
        mean_kl = float(mean_kl)
        if not math.isfinite(mean_kl):
            raise ValueError(f"mean KL is {mean_kl}; cannot adapt the KL coefficient")
        if self.use_kl and self.adaptive_kl:
            if mean_kl > self.beta_high * self.kl_target:
                if not stopped:
                    self.kl_coef.mul_(self.alpha)
            elif mean_kl < self.beta_low * self.kl_target:
                self.kl_coef.div_(self.alpha)
        return float(self.kl_coef)

    def reset(self) -> None:
        """Restore the initial λ."""
        self.kl_coef.fill_(self._kl_coef_init)

    def _get(self, tensordict: TensorDictBase, key: str) -> torch.Tensor:
        value = tensordict.get(key, None)
        if value is None:
            raise KeyError(
                f"{type(self).__name__} needs {key!r} in the batch (keys: {list(tensordict.keys())})"
            )
        return value

    def _entropy(self, dist: d.Distribution) -> torch.Tensor:
        try:
            return dist.entropy()
        except NotImplementedError:
            shape = torch.Size([self.samples_mc_entropy])
            if hasattr(dist, "rsample_and_log_prob"):
                _, log_prob = dist.rsample_and_log_prob(shape)
            elif dist.has_rsample:
                log_prob = dist.log_prob(dist.rsample(shape))
            else:
                log_prob = dist.log_prob(dist.sample(shape))
            return -log_prob.mean(0)

    def critic_loss(self, tensordict: TensorDictBase) -> torch.Tensor:
        """``loss_critic`` alone (the critic's epochs after the actor's early stop)."""
        target = self._get(tensordict, self.tensor_keys.value_target)
        value = self.critic_network(tensordict.copy()).get(self.tensor_keys.value)
        mse = (value - target).pow(2).mean()
        return self.critic_coeff * (0.5 * mse if self.half_mse else mse)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        keys = self.tensor_keys
        advantage = self._get(tensordict, keys.advantage)
        old_log_prob = self._get(tensordict, keys.sample_log_prob)
        action = self._get(tensordict, keys.action)
        target = self._get(tensordict, keys.value_target)
        if old_log_prob.requires_grad or action.requires_grad:
            raise RuntimeError("the stored action / action_log_prob require grad: collect them under no_grad")

        params_stored = all(k in tensordict.keys(True) for k in self.actor_network.dist_params_keys)
        if self.use_kl and not params_stored:
            raise KeyError(
                f"use_kl needs the old distribution parameters {self.actor_network.dist_params_keys} in the batch"
            )
        old_dist = self.actor_network.build_dist_from_params(tensordict) if params_stored else None
        if old_dist is not None and self.old_log_prob == "params":
            # Score π_old at the same stored action as π: both go through one atanh of the
            # float32 limit, so an unchanged policy has r = 1 even where tanh saturates. The
            # collector's log-prob scores the exact pre-tanh sample; atanh of the rounded
            # action misses it by up to several units near ±1 (clip fraction 0.57 at loc 6).
            old_log_prob = old_dist.log_prob(action).detach()

        work = tensordict.copy()  # shallow: the actor and critic overwrite loc/scale/state_value in it
        dist = self.actor_network.get_dist(work)
        log_prob = dist.log_prob(action)
        if advantage.shape != log_prob.shape and advantage.shape == (*log_prob.shape, 1):
            advantage = advantage.squeeze(-1)
        if advantage.shape != log_prob.shape:
            raise ValueError(
                f"advantage has shape {tuple(advantage.shape)}, log-prob {tuple(log_prob.shape)}"
            )
        if self.normalize_advantage and advantage.numel() > 1:
            advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)

        log_ratio = log_prob - old_log_prob
        ratio = log_ratio.exp()
        surrogate = ratio * advantage
        if self.clip_epsilon is not None:
            eps = self.clip_epsilon
            surrogate = torch.minimum(surrogate, ratio.clamp(1 - eps, 1 + eps) * advantage)
        loss_objective = -surrogate.mean()

        kl = None
        if old_dist is not None:
            kl = d.kl_divergence(pre_squash(old_dist), pre_squash(dist))
            while kl.ndim > log_prob.ndim:  # a plain (non-Independent) Normal: sum the action dims
                kl = kl.sum(-1)
            if self.use_kl:
                loss_objective = loss_objective + self.kl_coef * kl.mean()

        entropy = self._entropy(dist)
        value = self.critic_network(work).get(keys.value)
        if value.shape != target.shape:
            raise ValueError(
                f"state_value has shape {tuple(value.shape)}, value_target {tuple(target.shape)}"
            )
        mse = (value - target).pow(2).mean()
        out = TensorDict(
            {
                "loss_objective": loss_objective,
                "loss_critic": self.critic_coeff * (0.5 * mse if self.half_mse else mse),
                "loss_entropy": -self.entropy_coeff * entropy.mean(),
            },
            batch_size=[],
        )
        with torch.no_grad():
            if self.clip_epsilon is None:
                clip_fraction = torch.zeros((), device=ratio.device)
            else:
                clip_fraction = ((ratio - 1).abs() > self.clip_epsilon).float().mean()
            out.set("kl_approx", ((ratio - 1) - log_ratio).mean().detach())
            out.set("clip_fraction", clip_fraction)
            out.set("entropy", entropy.mean().detach())
            out.set("ratio", ratio.mean().detach())
            out.set("explained_variance", explained_variance(value.detach(), target))
            out.set("kl_coef", self.kl_coef.detach().clone())
            if kl is not None:
                out.set("kl", kl.mean().detach())
        return out
