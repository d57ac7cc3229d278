# @package _global_
# TD3LVSL after Lu et al. (2023): lane-level limits on MI, DSA and AA (15 actions), the
# lane densities as the state, and a hybrid reward w_e * v_MA - w_r * (TTC risk share).
# Their exact reward is not at hand: this form and its weights are our choice (README).
defaults:
  - override /algo: td3
  - override /model: density
experiment: td3lvsl
env:
  sim:
    controlled_areas: [MI, DSA, AA]
  reward:
    form: hybrid
    w_efficiency: 0.5
    w_risk: 0.5
