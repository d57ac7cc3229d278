# @package _global_
# DVS-PPO: the same PPO on the flat 44-vector.
defaults:
  - override /model: flat
experiment: ppo
