# @package _global_
# PPO settings for a preset where reading the traffic pays (issue 35; docs/GUIDE.md "PPO
# settings that a batch can credit"): the system objective (system_objective.yaml), the
# "clip" action path (a Gaussian in m/s: no flat ends), a learnt state-independent std
# (GAE, not the paired advantage, so it has a gradient), AR(1) noise that holds a draw for
# about 10 intervals (5 min) so that a batch can credit *when* the limits change, and a
# critic that reads the time. Budget: 100 iterations x 2 episodes x 2 workers = 400
# training episodes; 20 epochs of minibatches of 60 (24 a batch of 1440 decisions, 480
# gradient steps at most, ~3 s; the default 30 x 20 took ~40 s an update here, and 10 x 120
# moved the policy by a KL of only 0.005 an iteration, half the target). The early stop is at
# 4 x kl_target: at 1.5 x, one minibatch of 60 decisions stopped the update after 7-24 steps
# while the batch's KL was 0.005.
defaults:
  - /experiment/shared/system_objective
env:
  # a residual around the feedback study's fitted switch (benchmarks/results/state_dependent/
  # lanedrop_eidm_peak_wide: its plan while the 16 state lanes' mean occupancy is >= 0.08,
  # until it falls to 0.056, v_max otherwise). The untrained policy posts exactly the
  # switch's limits. Started as the study's constant plan instead (rg_feedback_plan), 400
  # episodes of DVS-RG tied that plan and never found the switch's gain: lanes 1-2 back at
  # v_max while the bottleneck is unloaded (docs/results/feedback.md). YAML reads a bare on/off
  # key as true/false: quote them
  base:
    controller: switch
    settings: {"on": 0.08, "off": 0.056, min_hold: 4, plan: [30.76, 12.88, 12.88, 30.76]}
model:
  squash: clip
  # the residual's std: 0.4 half ranges (3.6 m/s), as the run around the constant plan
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
