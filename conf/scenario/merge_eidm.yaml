# @package env.sim
# The paper's merge and demand with the capacity-drop driver variant (EIDM drive-off,
# assertive lane changes; dvs_rg/scenario/variant.py). Not the paper's drivers.
scenario: merge
driver: eidm
