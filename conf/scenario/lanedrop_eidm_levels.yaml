# @package env.sim
# lanedrop_eidm where each demand seed draws its own demand level in [0.7, 1.2] x the
# volumes: light traffic, where metering only costs time, to heavy (issue 21).
scenario: lanedrop
driver: eidm
demand_scale_range: [0.7, 1.2]
