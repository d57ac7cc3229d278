# @package _global_
# DVS-PPO (the flat lane vector) with every setting of rg_feedback but the state, so that
# DVS-RG - DVS-PPO is the graph's value on the preset where feedback pays (issue 35).
defaults:
  - /experiment/shared/ppo_feedback
  - /experiment/shared/switch_base
  - override /scenario: lanedrop_eidm_peak_wide
  - override /model: flat
experiment: ppo_feedback
