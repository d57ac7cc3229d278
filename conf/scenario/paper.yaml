# @package env.sim
# The paper's merge (docs/SCENARIO.md), its demand and its drivers: the default scenario.
scenario: merge
