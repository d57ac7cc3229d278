# @package _global_
# DVS-RG: PPO whose state is the graph of lanes.
defaults:
  - override /model: graph
experiment: rg
