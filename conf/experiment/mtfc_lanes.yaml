# @package _global_
# Lane-differentiated MTFC: one PI loop per DSA lane on the highest occupancy of the lanes it
# feeds within algo.depth hops; gains and target in algo (dvs_rg/algorithms/mtfc.py).
defaults:
  - override /algo: mtfc
experiment: mtfc_lanes
algo:
  variant: lanes
