# TD3 on the flat 44-vector (DVS-TD3): ReLU MLPs, tanh output onto [v_min, v_max].
state: flat
hidden: [256, 256]
critic_hidden: [256, 256]
activation: relu
init_limit: 28.0   # the actor starts at 28 m/s on every lane (the reproduced runs; PPO starts mid-range)
