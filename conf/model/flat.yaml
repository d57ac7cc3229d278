# DVS-PPO: an MLP on the flat 44-vector of (occupancy, speed) per lane.
state: flat
embed_dim: 8
hidden: [64, 64]
share_encoder: false
self_loops: true
normalize_adjacency: false
# initial policy: mean limit (m/s, null = middle of the range, 21.8 m/s) and pre-tanh std;
# std 1.0 explores about 14-29 m/s (±1 std). Measured: a fixed 28 m/s on every lane, the
# old start, is the worst fixed plan tried (AWT +41 % on the validation seeds), and PPO
# started there stayed within 1 m/s of it for 100 episodes.
init_limit: null
init_std: 1.0
