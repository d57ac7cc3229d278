# @package _global_
# DVS-RG with rg_congested's settings (experiment/shared/ppo_signal.yaml) on the paper's
# merge, to measure what they gain where the paper's settings gained nothing.
defaults:
  - /experiment/shared/ppo_signal
  - override /model: graph
experiment: rg_signal
