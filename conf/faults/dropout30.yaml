# 30 % of lane readings drop out (read 0) in each interval, lane by lane.
kind: dropout
rate: 0.3
