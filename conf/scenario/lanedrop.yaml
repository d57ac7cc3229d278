# @package env.sim
# A four-to-three lane drop (sumo/lanedrop/README.md), the paper's drivers.
scenario: lanedrop
