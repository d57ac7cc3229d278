# MTFC (after Carlson et al. 2011): a PI feedback on the bottleneck's occupancy; its gains,
# target and variant in MtfcSchema (dvs_rg/algorithms/mtfc.py documents them): algo.k_p=1.5.
defaults:
  - mtfc_schema  # dvs_rg/algorithms/mtfc.py: its settings and their defaults
  - _self_
name: mtfc
