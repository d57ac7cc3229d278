# @package _global_
# No-VSL: every DSA lane at the top of the range, through the same env and collector.
defaults:
  - override /algo: none
experiment: no_vsl
algo:
  name: no_vsl
