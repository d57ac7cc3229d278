"""Time-correlated, antithetic exploration, the state-independent scale and the time-reading critic."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.ppo import _init_mean
from dvs_rg.config.schemas import EnvConfig, ModelConfig, PPOConfig, TrainConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.models.exploration import CorrelatedExploration
from dvs_rg.models.heads import WithEpisodeTime, mlp
from dvs_rg.models.policy import make_actor_critic

LOW, HIGH = 12.88, 30.76
SPEC = Bounded(LOW, HIGH, shape=(3,))


def _actor(state_independent: bool = True, init_std: float = 0.7):
    torch.manual_seed(0)
    net = mlp(4, 3 if state_independent else 6, [8])
    _init_mean(net, SPEC, 28.0, scale_rows=not state_independent)
    actor, _ = make_actor_critic(
        net, mlp(4, 1, [8]), "observation", SPEC, state_independent_scale=state_independent,
        scale_mapping=f"biased_softplus_{init_std}", init_scale=init_std,
    )  # fmt: skip
    return actor


def _noise(td: TensorDict) -> torch.Tensor:
    """The pre-tanh standard-normal draw behind each sampled action."""
    u = (td["action"] - LOW) / (HIGH - LOW) * 2 - 1
    return (torch.atanh(u.double()) - td["loc"].double()) / td["scale"].double()


def _steps(policy, rows: int, times: list[int], seed: int = 0) -> list[TensorDict]:
    torch.manual_seed(seed)
    out = []
    for t in times:
        td = TensorDict({"observation": torch.randn(rows, 4), "time": torch.full((rows, 1), t)}, [rows])
        out.append(policy(td))
    return out


def test_episode_noise_is_held_for_the_episode_and_redrawn_at_the_next():
    policy = CorrelatedExploration(_actor(), "episode")
    steps = _steps(policy, 4, [3000, 3030, 3060, 3000, 3030])
    first = _noise(steps[0])
    for td in steps[1:3]:
        torch.testing.assert_close(_noise(td), first, atol=1e-4, rtol=0)
    assert (_noise(steps[3]) - first).abs().min() > 1e-3  # the time went back: a new episode
    torch.testing.assert_close(_noise(steps[4]), _noise(steps[3]), atol=1e-4, rtol=0)


def test_antithetic_partners_draw_opposite_noise():
    policy = CorrelatedExploration(_actor(), "episode", antithetic=True)
    for td in _steps(policy, 6, [3000, 3030]):
        z = _noise(td)
        torch.testing.assert_close(z[1::2], -z[0::2], atol=1e-4, rtol=0)
        assert z[0::2].abs().min() > 1e-4
    with pytest.raises(ConfigError, match="even number of workers"):
        _steps(policy, 3, [3000])


def test_ar1_noise_has_the_set_correlation_and_unit_marginals():
    rho = 0.8
    policy = CorrelatedExploration(_actor(), "ar1", rho=rho)
    z = torch.stack([_noise(td) for td in _steps(policy, 4000, [3000 + 30 * k for k in range(6)])])
    assert abs(float(z[-1].std()) - 1) < 0.05  # each step's noise is still N(0, 1): π's own marginal
    corr = float((z[1:] * z[:-1]).mean() / z[:-1].pow(2).mean())
    assert abs(corr - rho) < 0.04
    lag2 = float((z[2:] * z[:-2]).mean() / z[:-2].pow(2).mean())
    assert abs(lag2 - rho**2) < 0.04


def test_log_prob_is_pi_s_and_evaluation_is_the_deterministic_actor():
    actor = _actor()
    policy = CorrelatedExploration(actor, "episode")
    td = _steps(policy, 5, [3000])[0]
    dist = actor.build_dist_from_params(td)
    torch.testing.assert_close(td["action_log_prob"], dist.log_prob(td["action"]))
    obs = TensorDict({"observation": torch.randn(5, 4), "time": torch.full((5, 1), 3000)}, [5])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        torch.testing.assert_close(policy(obs.clone())["action"], actor(obs.clone())["action"])


@pytest.mark.parametrize("state_independent", [True, False])
def test_the_start_is_init_std_and_init_limit_on_every_state(state_independent):
    td = TensorDict({"observation": 5 * torch.randn(50, 4)}, [50])
    out = _actor(state_independent, init_std=0.7).module[0](td)
    torch.testing.assert_close(out["scale"], torch.full_like(out["scale"], 0.7), atol=0.05, rtol=0)
    u = (28.0 - LOW) / (HIGH - LOW)
    torch.testing.assert_close(out["loc"], torch.full_like(out["loc"], math.atanh(2 * u - 1)), atol=0.1, rtol=0)


def test_the_time_critic_reads_the_fraction_of_the_window():
    head = mlp(3, 1, [4])
    critic = WithEpisodeTime(head, 3000, 2400)
    x = torch.randn(2, 2)
    time = torch.tensor([[3000], [5400]])
    want = head(torch.cat([x, torch.tensor([[0.0], [1.0]])], -1))
    torch.testing.assert_close(critic(x, time), want)


@pytest.mark.parametrize(
    ("algo", "env", "match"),
    [
        ({"advantage": "paired"}, {"paired_demand": False}, "env.paired_demand"),
        ({"advantage": "paired"}, {"paired_demand": True, "num_workers": 3}, "env.num_workers"),
        ({"exploration": "episode", "antithetic": True}, {"collector": "processes"}, "algo.antithetic"),
        ({"exploration": "step", "antithetic": True}, {}, "algo.antithetic"),
        ({"exploration": "noisy"}, None, "algo.exploration"),
        ({"advantage": "td"}, None, "algo.advantage"),
        ({"exploration_rho": 1.0}, None, "algo.exploration_rho"),
    ],
)
def test_inconsistent_settings_are_refused(algo, env, match):
    with pytest.raises(ConfigError, match=match):
        TrainConfig(algo=PPOConfig(**algo), env=EnvConfig(**(env or {})), model=ModelConfig(), out_dir="x")


def test_a_congested_batch_holds_mirrored_episode_noise_and_paired_advantages(tmp_path):
    """rg_congested on real SUMO (a 4-minute smoke window): both workers run one demand, the
    pre-tanh noise is one draw per episode, negated between them, and the update logs the
    paired advantage's scale, the critic's steps and the explained variance around it."""
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from dvs_rg.config.schemas import apply_smoke, register_configs, to_dataclass
    from dvs_rg.training.run import Run

    register_configs()
    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        cfg = to_dataclass(compose("config", ["+experiment=rg_congested", f"out_dir={tmp_path}"]))
    cfg = apply_smoke(cfg)
    run = Run(cfg, {})
    try:
        _, batch = run.collection.collect(0)
        assert batch.shape == (2, 3 * cfg.env.sim.steps_per_episode)  # 3 episodes per worker
        assert torch.equal(batch["demand_seed"][0], batch["demand_seed"][1])
        z = _noise(batch)
        torch.testing.assert_close(z[1], -z[0], atol=2e-3, rtol=0)
        steps = cfg.env.sim.steps_per_episode
        episodes = z[0].reshape(3, steps, -1)
        torch.testing.assert_close(episodes, episodes[:, :1].expand_as(episodes), atol=2e-3, rtol=0)
        assert (episodes[1, 0] - episodes[0, 0]).abs().min() > 1e-3  # a fresh draw per episode
        stats = run.learner.update(batch, torch.Generator().manual_seed(0))
        assert stats["paired_advantage_std"] > 0
        assert stats["critic_steps"] >= stats["gradient_steps"] >= 1
        assert {"explained_variance_before", "explained_variance_after"} <= set(stats)
    finally:
        run.close()


def test_init_plan_starts_each_lane_at_its_own_limit_even_on_the_box_edge():
    torch.manual_seed(0)
    net = mlp(4, 3, [8])
    plan = [HIGH, LOW, 20.0]
    _init_mean(net, SPEC, plan, squash="clip")
    loc = net(5 * torch.randn(50, 4))
    want = 2 * (torch.tensor(plan) - LOW) / (HIGH - LOW) - 1  # half ranges: +1, -1, ...
    torch.testing.assert_close(loc, want.expand_as(loc), atol=0.05, rtol=0)


@pytest.mark.parametrize("plan, match", [([20.0, 20.0], "one speed per lane"), ([40.0, 20.0, 20.0], r"speeds in \[")])
def test_a_bad_init_plan_is_refused_by_name(plan, match):
    with pytest.raises(ConfigError, match=rf"model.init_plan.*{match}"):
        _init_mean(mlp(4, 3, [8]), SPEC, plan, squash="clip")


def test_init_plan_needs_the_clip_squash():
    with pytest.raises(ConfigError, match="model.init_plan.*'clip'"):
        ModelConfig(init_plan=[20.0, 20.0, 20.0, 20.0])


def test_a_sampled_policy_replays_its_noise_each_episode_and_leaves_the_global_generator():
    """SampledPolicy (state_value --sampled) samples as training did, under any exploration
    type, the same stream on every episode, and without moving the caller's generator."""
    from dvs_rg.models.exploration import SampledPolicy

    actor = _actor()
    sampled = SampledPolicy(actor, "ar1", 0.9, seed=3)
    obs = torch.randn(6, 1, 4)

    def episode() -> torch.Tensor:
        out = []
        for k in range(6):
            td = TensorDict({"observation": obs[k], "time": torch.full((1, 1), 3600.0 + 30 * k)}, [1])
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                out.append(sampled(td)["action"])
        return torch.cat(out)

    torch.manual_seed(123)
    before = torch.get_rng_state()
    first, second = episode(), episode()
    assert torch.equal(torch.get_rng_state(), before)
    assert torch.equal(first, second)  # a new episode (time going back) replays the stream
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        mean = actor(TensorDict({"observation": obs[:, 0]}, [6]))["action"]
    assert (first - mean).abs().min() > 1e-4  # sampled, not the mean
    with torch.no_grad():
        loc = sampled.explore.actor.module[0](TensorDict({"observation": obs[:, 0]}, [6]))["loc"]
    noise = _noise(TensorDict({"action": first, "loc": loc, "scale": torch.full((6, 3), 0.7)}, [6]))
    lag1 = float(torch.corrcoef(torch.stack([noise[:-1].flatten(), noise[1:].flatten()]))[0, 1])
    assert lag1 > 0.5  # AR(1) with ρ = 0.9: consecutive draws correlate
    with pytest.raises(ConfigError, match="exploration='gaussian'"):
        SampledPolicy(actor, "gaussian")
