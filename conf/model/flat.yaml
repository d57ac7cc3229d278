# DVS-PPO: an MLP on the flat 44-vector of (occupancy, speed) per lane.
state: flat
embed_dim: 8
hidden: [64, 64]
share_encoder: false
self_loops: true
normalize_adjacency: false
# initial policy: mean limit (m/s, null = middle of the range) and pre-tanh std;
# 28 m/s starts near no control (30.76 m/s), std 0.5 explores about 25-30 m/s
init_limit: 28.0
init_std: 0.5
