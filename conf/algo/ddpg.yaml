# DDPG as Wu et al. (2020) use it: actor lr 2e-4, critic lr 5e-4, gamma 0.9, soft update 0.01.
# torchrl's DDPGLoss with target actor and critic; 100 training episodes as for PPO.
name: ddpg
iterations: 50
episodes_per_iteration: 1
lr: 2.0e-4
critic_lr: 5.0e-4
anneal_lr: false
max_grad_norm: 10.0
gamma: 0.9
reward_loc: 0.65
reward_scale: 1.0
buffer_size: 100000
batch_size: 128
updates_per_step: 1.0
learning_starts: 160
tau: 0.01
exploration_sigma: 0.2
exploration_sigma_end: 0.02
