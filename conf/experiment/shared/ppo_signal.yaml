# @package _global_
# Issue 20's PPO settings, shared by rg_congested, ppo_congested and rg_signal (README "PPO
# settings that a batch can credit"): the system reward on paired demand, one mirrored
# pre-tanh noise draw per episode, advantages paired with the partner worker, a
# state-independent log-std, a critic that reads the time, three pairs an iteration, and
# best.pt by the validation tts_system on 4 validation seeds.
# Budget: 50 iterations x 3 episodes x 2 workers = 300 training episodes (~20 min on 2 cores).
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
