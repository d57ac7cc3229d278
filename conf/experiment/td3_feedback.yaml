# @package _global_
# DVS-TD3 on the preset where feedback pays (lanedrop_eidm_peak_wide) with the objective of
# rg_feedback.yaml (shared/system_objective.yaml). Budget: 100 iterations x 2 episodes x 2
# workers = 400 training episodes, the PPO learners' (issue 35).
defaults:
  - /experiment/shared/system_objective
  - override /scenario: lanedrop_eidm_peak_wide
  - override /algo: td3
  - override /model: td3
algo:
  iterations: 100
  episodes_per_iteration: 2
experiment: td3_feedback
