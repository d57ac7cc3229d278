# @package _global_
# DVS-RG with the settings of rg_congested (issue 20: episode-long antithetic exploration,
# paired advantages, a state-independent log-std, a time-reading critic, the system reward,
# paired demand, best.pt by validation tts_system) on the paper's merge, to measure what
# they gain where the paper's settings gained nothing.
# Budget: 50 iterations x 3 episodes x 2 workers = 300 training episodes.
defaults:
  - override /model: graph
experiment: rg_signal
model:
  init_limit: 28.0
  init_std: 1.0
  state_independent_scale: true
  critic_time: true
env:
  paired_demand: true
  reward:
    form: system
  eval_demand_seeds: [10001, 10002, 10003, 10004]
algo:
  iterations: 50
  episodes_per_iteration: 3
  exploration: episode
  antithetic: true
  advantage: paired
  lr: 1.0e-3
  reward_loc: -1.0
logger:
  select: tts_system
