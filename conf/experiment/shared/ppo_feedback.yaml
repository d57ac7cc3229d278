# @package _global_
# PPO settings for a preset where reading the traffic pays (issue 35; docs/GUIDE.md "PPO
# settings that a batch can credit"): the system objective (system_objective.yaml), the
# "clip" action path (a Gaussian in m/s: no flat ends), a learnt state-independent std
# (GAE, not the paired advantage, so it has a gradient), AR(1) noise that holds a draw for
# about 10 intervals (5 min) so that a batch can credit *when* the limits change, and a
# critic that reads the time (rg_feedback and ppo_feedback add the switch as their base:
# shared/switch_base.yaml). Budget: 100 iterations x 2 episodes x 2 workers = 400
# training episodes; 20 epochs of minibatches of 60 (24 a batch of 1440 decisions, 480
# gradient steps at most, ~3 s; the default 30 x 20 took ~40 s an update here, and 10 x 120
# moved the policy by a KL of only 0.005 an iteration, half the target). The early stop is at
# 4 x kl_target: at 1.5 x, one minibatch of 60 decisions stopped the update after 7-24 steps
# while the batch's KL was 0.005.
defaults:
  - /experiment/shared/system_objective
model:
  squash: clip
  # the std: 0.4 half ranges (3.6 m/s)
  init_std: 0.4
  state_independent_scale: true
  critic_time: true
algo:
  iterations: 100
  episodes_per_iteration: 2
  exploration: ar1
  exploration_rho: 0.9
  advantage: gae
  epochs: 20
  minibatch_size: 60
  kl_stop: 4.0
