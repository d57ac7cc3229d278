# @package _global_
# Lane-differentiated MTFC: one PI loop per DSA lane on the highest occupancy of the lanes it
# feeds within mtfc.depth hops; gains and target in mtfc: (dvs_rg/algorithms/mtfc.py).
defaults:
  - override /algo: none
experiment: mtfc_lanes
algo:
  name: mtfc
mtfc:
  variant: lanes
