# The environment: EnvConfig's defaults (dvs_rg/config/schemas.py, the one home of each default):
# the freeway merge of docs/SCENARIO.md (its sim window 3000-5400 s after a warm-up from
# 2700 s, 30-s control intervals, limits in [12.88, 30.76] m/s), 2 SUMO workers, 16
# training demands per worker, and validation seeds 10001-10008 (dvs_rg/config/seeds.py) for
# eval_every and the pick of best.pt. The scenario group (conf/scenario/) sets env.sim.
