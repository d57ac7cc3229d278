# DVS-RG: H' = sigmoid(E V W^T) on the 22 lane nodes, then an MLP: ModelConfig's defaults
# (dvs_rg/config/schemas.py): embed_dim 8, hidden [64, 64], separate encoders for actor and critic,
# self-loops, no adjacency normalisation, a mid-range start (init_limit null: 21.8 m/s) with
# pre-tanh std 1.0 (about 14-29 m/s at ±1 std; a fixed 28 m/s everywhere, the old start, was
# the worst fixed plan tried, and PPO started there stayed within 1 m/s of it).
