"""Losses: the hand-written PPO loss with clipped surrogate and adaptive KL penalty (paper Algorithm 1)."""

from dvs_rg.objectives.ppo import AdaptiveKLClipPPOLoss

__all__ = ["AdaptiveKLClipPPOLoss"]
