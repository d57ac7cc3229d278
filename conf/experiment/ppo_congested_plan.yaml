# @package _global_
# DVS-PPO with every setting of rg_congested_plan but the state (the flat lane vector), so
# that DVS-RG - DVS-PPO is the graph's value around the whole-box plan.
defaults:
  - /experiment/shared/congested_plan
  - override /scenario: lanedrop_eidm
  - override /model: flat
experiment: ppo_congested_plan
