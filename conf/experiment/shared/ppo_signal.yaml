# @package _global_
# Issue 20's PPO settings, shared by rg_congested, ppo_congested and rg_signal (docs/GUIDE.md "PPO
# settings that a batch can credit"): the system objective (system_objective.yaml), one
# mirrored pre-tanh noise draw per episode, advantages paired with the partner worker, a
# state-independent log-std, a critic that reads the time, and three pairs an iteration.
# Budget: 50 iterations x 3 episodes x 2 workers = 300 training episodes (~20 min on 2 cores).
defaults:
  - /experiment/shared/system_objective
model:
  init_limit: 28.0   # start near no control (as DVS-TD3 does): mid-range limits cost TTS on every lane
  state_independent_scale: true   # init_std 1.0 (the default): ±1 std covers about 20-30 m/s around the start
  critic_time: true
algo:
  episodes_per_iteration: 3   # three antithetic pairs an update: one pair's gradient is a single random direction
  exploration: episode
  antithetic: true
  advantage: paired
  sigma_schedule: [1.0, 0.2]   # antithetic pairs give the std no gradient (issue 35): it follows this line
  lr: 1.0e-3   # the KL stop bounds each iteration's step; 3e-4 moved the mean too little
