# @package env.sim
# The merge with its bottleneck moved from the diverge to the merge: a heavier on-ramp
# (x1.5), fewer exiting vehicles (off-ramp share 0.10) and mainline demand x1.2.
scenario: merge
demand_scale: 1.2
onramp_scale: 1.5
offramp_share: 0.10
