# PPO: clipped surrogate + adaptive KL penalty (paper Algorithm 1). Every setting is
# PPOConfig's default (dvs_rg/config/schemas.py, the one home of each default): 50 iterations x
# 1 episode x 2 workers = 100 training episodes (the paper's budget); 30 epochs of
# minibatches of 20, 240 gradient steps an iteration, which the adaptive KL penalty bounds.
defaults:
  - ppo_schema  # dvs_rg/config/schemas.py: this algorithm's own settings and their defaults
  - _self_
name: ppo
