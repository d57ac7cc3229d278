# The freeway merge (docs/SCENARIO.md); every key of sim is a SimConfig field.
sim:
  scenario: merge
  window_begin: 3000
  window_end: 5400
  warmup_begin: 2700
  control_interval: 30
  v_min: 12.88
  v_max: 30.76
  v_c_min: 5.0
  ttc_threshold: 3.0
  reward_form: gated
  time_to_teleport: -1
num_workers: 2
demand_pool: 16
# validation seeds: every eval_every iterations, and the pick of best.pt
eval_demand_seeds: [10001, 10002, 10003, 10004, 10005, 10006, 10007, 10008]
shared_limit: false
