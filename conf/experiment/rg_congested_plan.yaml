# @package _global_
# DVS-RG on the congested preset, started as the whole-box plan (shared/congested_plan.yaml).
defaults:
  - /experiment/shared/congested_plan
  - override /scenario: lanedrop_eidm
  - override /model: graph
experiment: rg_congested_plan
