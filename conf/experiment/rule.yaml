# @package _global_
# DVS-Rule (after Yuan et al. 2022): occupancy and flow thresholds downstream of each DSA
# lane; thresholds in algo (conf/algo/rule.yaml, dvs_rg/algorithms/rule.py).
defaults:
  - override /algo: rule
experiment: rule
