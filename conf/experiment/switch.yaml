# @package _global_
# The switching feedback reference (issue 34): posts algo.plan while the mean lane
# occupancy is at algo.on or above, until it falls to algo.off, and v_max otherwise
# (conf/algo/switch.yaml; dvs_rg/algorithms/switch.py).
defaults:
  - override /algo: switch
experiment: switch
