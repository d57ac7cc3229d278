# @package env.sim
# lanedrop_eidm where demand rises and falls within the episode, at a time drawn per demand
# seed (issue 34; dvs_rg/scenario/peak.py): the 6300 veh/h of the window's hour held flat,
# x a shoulder scale drawn in peak_shoulder, ramping in 5 min to a peak scale drawn in
# peak_level that holds for a duration drawn in peak_duration from an onset drawn in the
# first half of the window, then back down. A 100-min window (200 intervals) from 3600 s,
# filled from 3000 s, fits a shoulder, the peak and a shoulder: the earliest ramp up starts
# 5 min in, the latest ramp down ends 10 min before the end. How the values were chosen:
# docs/results/feedback.md.
scenario: lanedrop
driver: eidm
warmup_begin: 3000
window_begin: 3600
window_end: 9600
peak_level: [0.95, 1.05]
peak_shoulder: [0.4, 0.5]
peak_onset: [600, 2700]
peak_duration: [1800, 2400]
