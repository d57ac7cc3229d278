"""TD3 and DDPG on the real environment: shapes, bounded actions, learning steps."""

from __future__ import annotations

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.registry import build_learner
from dvs_rg.config.schemas import EnvConfig, ModelConfig, OffPolicyConfig
from dvs_rg.envs.faults import LaneSensorFaults
from dvs_rg.envs.merge_env import lane_adjacency, make_env, with_faults
from dvs_rg.envs.setup import configure
from tests.conftest import SHORT


def _learner(env, name: str, state: str, **model):
    algo = OffPolicyConfig(name=name, learning_starts=4, batch_size=4, updates_per_step=1.0)
    cfg = ModelConfig(state=state, hidden=[16], activation="relu", **model)
    return build_learner(cfg, algo, env, lane_adjacency(SHORT))


def test_td3_and_ddpg_actors_stay_in_range_under_nan_and_extreme_readings_and_learn():
    env = with_faults(make_env(SHORT, seed=3), LaneSensorFaults("nan", 0.5, seed=3))
    try:
        for name, state, squash in (
            ("td3", "flat", "tanh"),
            ("ddpg", "flat", "sigmoid"),
            ("td3", "graph", "tanh"),
        ):
            actor, learner = _learner(env, name, state, squash=squash)
            with torch.no_grad():
                td = env.rollout(4, policy=learner.policy)  # exploration noise on
            for actions in (td["action"], actor(td.clone())["action"]):
                assert torch.isfinite(actions).all() and ((actions >= 12.88) & (actions <= 30.76)).all()
            extreme = td[:1].clone()
            for key in ("observation", "lane_nodes"):
                extreme[key] = torch.full_like(extreme[key], 1e6)
            limits = actor(extreme)["action"]
            assert torch.isfinite(limits).all() and ((limits >= 12.88) & (limits <= 30.76)).all()
            before = [p.detach().clone() for p in actor.parameters()]
            stats = learner.update(td.unsqueeze(0))
            assert stats["gradient_steps"] == 4 and stats["buffer_size"] == 4
            assert any(not torch.equal(a, p) for a, p in zip(before, actor.parameters(), strict=True))
    finally:
        env.close()


def test_the_deterministic_actor_starts_near_its_initial_limit():
    env = make_env(SHORT, seed=3)
    try:
        actor, _ = _learner(env, "td3", "flat", init_limit=28.0)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td = env.rollout(2, policy=actor)
        assert torch.allclose(td["action"], torch.full_like(td["action"], 28.0), atol=0.5)
    finally:
        env.close()


def test_td3lvsl_controls_fifteen_lanes_and_trains_on_the_hybrid_reward():
    from dataclasses import replace

    cfg = EnvConfig(sim=replace(SHORT, controlled_areas=["MI", "DSA", "AA"]))
    cfg.reward.form = "hybrid"
    env = configure(make_env(cfg.sim, seed=4), cfg, training=True)
    try:
        assert env.full_action_spec_unbatched["action"].shape == (15,)
        td = env.rollout(2, policy=lambda td: td.set("action", torch.full((15,), 20.0)))
        lib = env.base_env.session._lib
        assert [lib.lane.getMaxSpeed(lane) for lane in env.base_env.session.controlled_lanes] == [20.0] * 15
        nxt = td["next"]
        hybrid = 0.5 * nxt["v_ma"] - 0.5 * (1 - nxt["npc_share"])
        torch.testing.assert_close(nxt["reward"], hybrid)
        assert env.observation_spec["density"].shape == (22,)
    finally:
        env.close()
