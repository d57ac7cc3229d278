"""The training rewards other than the paper's, one home for both environments: the TorchRL
transforms (:class:`~dvs_rg.envs.transforms.HybridReward`, ``SystemTimeReward``) and the
Gymnasium env compute them here, on tensors or floats alike. ``env.reward.form`` is one of
``REWARDS``; evaluation always scores the paper's reward."""

from __future__ import annotations

from dvs_rg.config.schemas import REWARDS  # noqa: F401 (the forms' one home)
from dvs_rg.core.errors import check


def hybrid(v_ma, npc_share, w_efficiency: float, w_risk: float):
    """TD3LVSL's reward (after Lu et al. 2023): w_efficiency · v̄_MA − w_risk · (1 − N̄PC),
    1 − N̄PC the interval's share of vehicles under the TTC threshold."""
    return w_efficiency * v_ma - w_risk * (1.0 - npc_share)


def check_hybrid_weights(w_efficiency: float, w_risk: float) -> None:
    check(w_efficiency >= 0 and w_risk >= 0 and w_efficiency + w_risk > 0, "env.reward weights",
          (w_efficiency, w_risk), "two numbers >= 0, not both 0")  # fmt: skip


def system_scale(control_interval: float, ref: float) -> float:
    """The factor of :func:`system`: 3600 / (Δt · ref), checked."""
    check(ref > 0, "env.reward.system_ref", ref, "a number of vehicles > 0")
    return 3600.0 / (float(control_interval) * float(ref))


def system(tts_before, tts_after, scale: float):
    """−N̄ / ref over the interval, read as the growth of ``tts_system`` (veh·h) times
    ``scale`` (:func:`system_scale`): an episode's return is −TTS_system·3600 / (Δt·ref), so
    holding traffic outside the network gains nothing."""
    return -scale * (tts_after - tts_before)
