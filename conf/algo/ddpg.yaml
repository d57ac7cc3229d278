# DDPG as Wu et al. (2020) use it: actor lr 2e-4, critic lr 5e-4, gamma 0.9, soft update 0.01.
# torchrl's DDPGLoss with target actor and critic; 100 training episodes as for PPO. What
# differs from OffPolicyConfig's defaults (dvs_rg/config/schemas.py).
defaults:
  - offpolicy_schema  # dvs_rg/config/schemas.py: this algorithm's own settings and their defaults
  - _self_
name: ddpg
lr: 2.0e-4
critic_lr: 5.0e-4
anneal_lr: false
max_grad_norm: 10.0
gamma: 0.9
tau: 0.01
