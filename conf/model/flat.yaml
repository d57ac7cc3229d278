# DVS-PPO: an MLP on the flat 44-vector of (occupancy, speed) per lane.
state: flat
embed_dim: 8
hidden: [64, 64]
share_encoder: false
self_loops: true
normalize_adjacency: false
