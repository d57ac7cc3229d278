# @package _global_
# Issue 35 on the congested preset: issue 20's PPO settings (shared/ppo_signal.yaml), started
# as the headroom study's whole-box constant plan (benchmarks/results/headroom: -16.8 % of
# tts_system on the test seeds) and learning a residual around it through the "clip" action
# path (a Gaussian in m/s, no flat ends). The initial policy is a selection candidate, so a
# run keeps the plan unless a later policy beats it by the paired margin on the 12
# validation seeds. Its std follows 0.3 -> 0.1 half ranges (2.7 -> 0.9 m/s) instead of
# 1.0 -> 0.2 (8.9 -> 1.8 m/s), which around a good plan mostly measures the cost of noise.
defaults:
  - /experiment/shared/ppo_signal
model:
  init_limit: null
  squash: clip
  init_plan: [24.0941, 14.8441, 13.625, 15.7186]
algo:
  sigma_schedule: [0.3, 0.1]
