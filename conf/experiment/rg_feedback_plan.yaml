# @package _global_
# rg_feedback's first run (issue 35; benchmarks/results/feedback_plan): the same settings,
# but no base controller: the policy starts as the feedback study's best constant plan
# (lanes 1-2 at v_min) and learns a residual around it. Measured on the 12 validation seeds
# (No-VSL 284.77, the plan 273.05 veh·h): started at 30 m/s with a std of 8.9 m/s, DVS-RG
# went from 286.5 to 297-304 by iteration 70; at 28 m/s with 2.7 m/s, 100 episodes left it
# where it started; started at the plan, it tied the plan on the 24 test seeds.
defaults:
  - /experiment/shared/ppo_feedback
  - override /scenario: lanedrop_eidm_peak_wide
  - override /model: graph
model:
  init_plan: [30.76, 12.88, 12.88, 30.76]
experiment: rg_feedback_plan
