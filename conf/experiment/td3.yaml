# @package _global_
# DVS-TD3: TD3 on the same state (flat 44-vector), action and reward as DVS-PPO.
defaults:
  - override /algo: td3
  - override /model: td3
experiment: td3
