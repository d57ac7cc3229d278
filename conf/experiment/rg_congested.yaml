# @package _global_
# DVS-RG on the congested preset (lanedrop_eidm, the headroom study's pick: make congested).
# What differs from +experiment=rg, and why (README "The congested preset"):
# - the reward tracks the system's total time (env.reward.form=system), the metric the
#   preset has headroom on; the paper's reward stays the default elsewhere;
# - both workers of an iteration run the same demand seed (env.paired_demand) and the
#   advantages are standardised per demand seed, so an advantage is the policy's, not the demand's;
# - best.pt is picked by the validation tts_system, on 4 validation seeds every 10 iterations.
# Budget: 50 iterations x 2 workers = 100 training episodes (~12 min on 2 cores).
defaults:
  - override /scenario: lanedrop_eidm
  - override /model: graph
experiment: rg_congested
model:
  init_limit: 28.0   # start near no control (as DVS-TD3 does): mid-range limits cost TTS on every lane
env:
  paired_demand: true
  reward:
    form: system
  eval_demand_seeds: [10001, 10002, 10003, 10004]
algo:
  advantage_norm: seed
  reward_loc: -1.0
logger:
  select: tts_system
