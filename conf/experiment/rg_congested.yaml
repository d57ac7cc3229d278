# @package _global_
# DVS-RG on the congested preset (lanedrop_eidm: make congested) with issue 20's PPO
# settings (experiment/shared/ppo_signal.yaml; docs/results/congested.md).
defaults:
  - /experiment/shared/ppo_signal
  - override /scenario: lanedrop_eidm
  - override /model: graph
experiment: rg_congested
