# @package _global_
# Lane-differentiated MTFC on the lane drop (scenario=lanedrop), its gains tuned on the
# validation seeds 10001-10006 by `make headroom` (efficiency search, 16 CMA-ES evaluations;
# benchmarks/results/headroom/lanedrop/rows.json). On the 24 test seeds: tts_system -3.2 %
# [-4.5, -1.8], NPC -12.3 % [-14.4, -10.3] against No-VSL. The safety search kept the
# default gains (+experiment=mtfc_lanes scenario=lanedrop): NPC -13.5 %, tts_system -2.8 %.
defaults:
  - override /algo: mtfc
  - override /scenario: lanedrop
experiment: mtfc_lanedrop
algo:
  variant: lanes
  occupancy_target: 0.1417
  k_p: 2.825
  k_i: 0.3077
  b_min: 0.0330
