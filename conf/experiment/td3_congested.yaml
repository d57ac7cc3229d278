# @package _global_
# DVS-TD3 on the congested preset (lanedrop_eidm) with the objective of rg_congested.yaml
# (shared/system_objective.yaml); TD3's replay buffer needs no advantage normalisation.
# Budget: 50 iterations x 2 workers = 100 training episodes.
defaults:
  - /experiment/shared/system_objective
  - override /scenario: lanedrop_eidm
  - override /algo: td3
  - override /model: td3
experiment: td3_congested
