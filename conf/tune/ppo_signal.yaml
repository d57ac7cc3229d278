# The search space of the issue-20 PPO settings (+experiment=rg_congested; docs/results/congested.md "Tuning"):
# the exploration's shape and size, the pairs per update, the step and the trust region.
# A trial is a 300-episode run (~20 min here): a 20-trial study is about 7 h on 2 cores.
algo.exploration: {type: categorical, choices: [episode, ar1]}
algo.exploration_rho: {type: float, low: 0.8, high: 0.99}
algo.episodes_per_iteration: {type: categorical, choices: [1, 2, 3, 4]}
algo.lr: {type: float, low: 3.0e-4, high: 3.0e-3, log: true}
algo.kl_target: {type: float, low: 0.005, high: 0.05, log: true}
model.init_std: {type: float, low: 0.5, high: 1.5}
