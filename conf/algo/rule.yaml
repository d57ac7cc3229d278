# DVS-Rule (after Yuan et al. 2022): occupancy and flow thresholds downstream of each DSA
# lane, in RuleSchema (dvs_rg/algorithms/rule.py documents them): algo.occupancy_high=0.3.
defaults:
  - rule_schema  # dvs_rg/algorithms/rule.py: its settings and their defaults
  - _self_
name: rule
