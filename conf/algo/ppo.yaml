# PPO: clipped surrogate + adaptive KL penalty (paper Algorithm 1).
# 50 iterations x 1 episode x 2 workers = 100 training episodes (the paper's budget).
name: ppo
iterations: 50
episodes_per_iteration: 1
# 30 epochs of minibatches of 20: 240 gradient steps per iteration, 12000 in all (the
# adaptive KL penalty bounds each iteration's step)
epochs: 30
minibatch_size: 20
lr: 3.0e-4
critic_lr: 1.0e-3
anneal_lr: true   # both learning rates fall linearly to 0 over the iterations
max_grad_norm: 0.5
gamma: 0.99
gae_lambda: 0.95
clip_epsilon: 0.2
use_kl: true
kl_coef: 0.2
kl_target: 0.01
beta_low: 0.5
beta_high: 2.0
alpha: 1.5
entropy_coeff: 0.0
critic_coeff: 0.5
normalize_advantage: true
# advantages and value targets use (r - reward_loc) / reward_scale (logged returns stay raw)
reward_loc: 0.65
reward_scale: 1.0
