# @package _global_
# DVS-RG on the preset where feedback pays (lanedrop_eidm_peak_wide) with the closed-loop
# PPO settings of experiment/shared/ppo_feedback.yaml (issue 35).
defaults:
  - /experiment/shared/ppo_feedback
  - /experiment/shared/switch_base
  - override /scenario: lanedrop_eidm_peak_wide
  - override /model: graph
experiment: rg_feedback
