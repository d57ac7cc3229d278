# The PPO search space of `python -m dvs_rg.tune` (docs/results/congested.md "Tuning"): the trust region and
# the step size, the settings that benchmarks/ppo_trust_region.py shows to bind first.
algo.lr: {type: float, low: 3.0e-5, high: 1.0e-3, log: true}
algo.kl_target: {type: float, low: 0.003, high: 0.05, log: true}
algo.epochs: {type: int, low: 4, high: 30}
algo.minibatch_size: {type: categorical, choices: [20, 40, 80]}
algo.gae_lambda: {type: float, low: 0.8, high: 0.99}
model.init_std: {type: float, low: 0.3, high: 1.5}
