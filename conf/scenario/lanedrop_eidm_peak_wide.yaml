# @package env.sim
# lanedrop_eidm_peak on a 3-hour window whose peak may start anywhere in its first 100 min
# (issue 34): the preset where reading the traffic pays. The shoulders (x0.4-0.5 of the
# window hour's 6300 veh/h) last at least 30 min after the latest peak, so a plan held all
# day pays for them, and the onset's 90-min range is wider than a clock plan can cover
# cheaply. A 180-min window (360 intervals) from 3600 s, filled from 3000 s; an episode
# takes about 8.4 s of wall time with 2 workers. How the values were chosen:
# docs/results/feedback.md.
scenario: lanedrop
driver: eidm
warmup_begin: 3000
window_begin: 3600
window_end: 14400
peak_level: [0.95, 1.05]
peak_shoulder: [0.4, 0.5]
peak_onset: [600, 6000]
peak_duration: [1800, 2400]
