# @package env.sim
# The paper's merge (SCENARIO.md), its demand and its drivers: the default scenario.
scenario: merge
