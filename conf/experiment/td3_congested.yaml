# @package _global_
# DVS-TD3 on the congested preset (lanedrop_eidm): the reward, the paired demand and the
# model selection of rg_congested.yaml; TD3's replay buffer needs no advantage normalisation.
# Budget: 50 iterations x 2 workers = 100 training episodes.
defaults:
  - override /scenario: lanedrop_eidm
  - override /algo: td3
  - override /model: td3
experiment: td3_congested
env:
  paired_demand: true
  reward:
    form: system
  eval_demand_seeds: [10001, 10002, 10003, 10004]
algo:
  reward_loc: -1.0
logger:
  select: tts_system
