# @package _global_
# VS-PPO: one limit for all five lanes, flat state.
defaults:
  - override /model: flat
experiment: vs_ppo
env:
  shared_limit: true
