# @package env.sim
# The lane drop with the capacity-drop driver variant (EIDM; dvs_rg/scenario/variant.py).
scenario: lanedrop
driver: eidm
