# @package _global_
# DVS-PPO (the same PPO on the flat lane vector) on the congested preset (make congested):
# every setting of rg_congested but the state, so that DVS-RG − DVS-PPO is the graph's value.
defaults:
  - /experiment/shared/ppo_signal
  - override /scenario: lanedrop_eidm
  - override /model: flat
experiment: ppo_congested
