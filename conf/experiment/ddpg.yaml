# @package _global_
# DVS-DDPG after Wu et al. (2020): their actor-critic and step sizes, limits in 5-mph steps.
defaults:
  - override /algo: ddpg
  - override /model: ddpg
experiment: ddpg
env:
  action_step: 2.2352   # 5 mph: v_min + k * 5 mph, k = 0..8
