# TD3 (torchrl's TD3Loss, a replay buffer): what differs from OffPolicyConfig's defaults, which
# hold the shared ones (50 iterations x 1 episode, gamma, the buffer, the target smoothing
# and the exploration noise; dvs_rg/config/schemas.py).
defaults:
  - offpolicy_schema  # dvs_rg/config/schemas.py: this algorithm's own settings and their defaults
  - _self_
name: td3
critic_lr: 3.0e-4
anneal_lr: false
max_grad_norm: 10.0
