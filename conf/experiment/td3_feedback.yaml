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
  # the exploration noise anneals over the whole run, as td3_congested's does (its default
  # 8000 frames are 100 episodes of 80 steps): 400 episodes of 360 steps here. With 8000,
  # it reached its end (0.02) at iteration 6 of 100.
  exploration_anneal_frames: 144000
experiment: td3_feedback
