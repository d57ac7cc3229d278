# TD3LVSL (Lu et al. 2023): the lane densities alone, ReLU MLPs, tanh output.
state: density
hidden: [256, 256]
critic_hidden: [256, 256]
activation: relu
init_limit: 28.0
