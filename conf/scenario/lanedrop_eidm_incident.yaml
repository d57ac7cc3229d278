# @package env.sim
# lanedrop_eidm where half of the demand seeds have an incident: one lane after the drop
# (m8) crawls at 1 m/s for 10-20 min (SimConfig's incident_speed and incident_duration)
# from a time drawn in the window, all drawn from the demand seed. A constant plan cannot
# react to it; the candidate preset where the best plan depends on the traffic (issue 21).
scenario: lanedrop
driver: eidm
incident_probability: 0.5
