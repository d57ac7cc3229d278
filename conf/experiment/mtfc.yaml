# @package _global_
# MTFC (after Carlson, Papageorgiou, Messmer et al. 2011): a PI feedback on the merge area's
# occupancy sets one limit on every DSA lane; gains and target in algo
# (conf/algo/mtfc.yaml; dvs_rg/algorithms/mtfc.py documents them).
defaults:
  - override /algo: mtfc
experiment: mtfc
