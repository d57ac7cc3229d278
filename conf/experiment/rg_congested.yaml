# @package _global_
# DVS-RG on the congested preset (lanedrop_eidm, the headroom study's pick: make congested).
# What differs from +experiment=rg (the paper's settings), and why (README "The congested
# preset", issue 20's diagnosis):
# - the reward tracks the system's total time (env.reward.form=system), the metric the
#   preset has headroom on; the paper's reward stays the default elsewhere;
# - exploration a batch can credit: one pre-tanh noise draw per episode, mirrored (ξ, -ξ)
#   between the two workers, which run the same demand seed (env.paired_demand); the
#   advantage is the return-to-go difference with that partner, over a running std;
# - a state-independent log-std, so the trust region is spent on the mean, not on σ;
# - a critic that reads the episode's time (its epochs are not cut by the actor's KL stop);
# - best.pt is picked by the validation tts_system, on 4 validation seeds every 10 iterations.
# Budget: 50 iterations x 3 episodes x 2 workers = 300 training episodes (~20 min on 2 cores).
defaults:
  - override /scenario: lanedrop_eidm
  - override /model: graph
experiment: rg_congested
model:
  init_limit: 28.0   # start near no control (as DVS-TD3 does): mid-range limits cost TTS on every lane
  init_std: 1.0      # ±1 std covers about 20-30 m/s around the start
  state_independent_scale: true
  critic_time: true
env:
  paired_demand: true
  reward:
    form: system
  eval_demand_seeds: [10001, 10002, 10003, 10004]
algo:
  iterations: 50
  episodes_per_iteration: 3   # three antithetic pairs an update: one pair's gradient is a single random direction
  exploration: episode
  antithetic: true
  advantage: paired
  lr: 1.0e-3   # the KL stop bounds each iteration's step; 3e-4 moved the mean too little
  reward_loc: -1.0
logger:
  select: tts_system
