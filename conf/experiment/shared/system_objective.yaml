# @package _global_
# The objective of the congested comparison, shared by every learner there (DVS-RG, DVS-PPO
# and DVS-TD3 through ppo_signal.yaml or directly): the system reward (it sums to
# -tts_system) on paired demand (the workers of an iteration run the same demand seed),
# rewards centred on -1, and best.pt picked by the validation tts_system on 12 validation
# seeds, the initial policy a candidate, a later one kept only if its paired gain passes one
# standard error (issue 35: 4 seeds picked checkpoints a few veh·h worse).
env:
  paired_demand: true
  reward:
    form: system
  eval_demand_seeds: [10001, 10002, 10003, 10004, 10005, 10006, 10007, 10008, 10009, 10010, 10011, 10012]
algo:
  reward_loc: -1.0
logger:
  select: tts_system
  select_margin: 1.0
