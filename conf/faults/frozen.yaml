# Frozen detectors: each lane's detector freezes with probability 2 % per interval and stays
# stuck at its last reading: about 55 % of lanes are frozen halfway through an 80-interval
# episode and 80 % at its end.
kind: freeze
rate: 0.02
