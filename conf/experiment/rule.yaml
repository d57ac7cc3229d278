# @package _global_
# DVS-Rule (after Yuan et al. 2022): occupancy and flow thresholds downstream of each DSA
# lane; thresholds in rule: (dvs_rg/algorithms/rule.py documents them).
defaults:
  - override /algo: none
experiment: rule
algo:
  name: rule
