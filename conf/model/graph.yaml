# DVS-RG: H' = sigmoid(E V W^T) on the 22 lane nodes, then an MLP.
state: graph
embed_dim: 8
hidden: [64, 64]
share_encoder: false
self_loops: true
normalize_adjacency: false
