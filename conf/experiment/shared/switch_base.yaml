# @package _global_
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
