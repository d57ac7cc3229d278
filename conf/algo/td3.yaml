# TD3 (torchrl's TD3Loss): twin critics, delayed actor, target smoothing; a replay buffer.
# 50 iterations x 1 episode x 2 workers = 100 training episodes, as for PPO.
name: td3
iterations: 50
episodes_per_iteration: 1
lr: 3.0e-4
critic_lr: 3.0e-4
anneal_lr: false
max_grad_norm: 10.0
gamma: 0.99
reward_loc: 0.65   # rewards enter the buffer as (r - reward_loc) / reward_scale
reward_scale: 1.0
buffer_size: 100000
batch_size: 128
updates_per_step: 1.0     # gradient steps per collected transition
learning_starts: 160      # one iteration of transitions before the first step
tau: 0.005
policy_delay: 2
policy_noise: 0.1         # target smoothing noise, fraction of the action range
noise_clip: 0.25
exploration_sigma: 0.2    # Gaussian exploration, fraction of the range, annealed to...
exploration_sigma_end: 0.02
