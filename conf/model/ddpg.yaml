# Wu et al. (2020): actor one hidden layer of 60 ReLU units with a sigmoid output,
# critic one hidden layer of 50; on the flat 44-vector.
state: flat
hidden: [60]
critic_hidden: [50]
activation: relu
squash: sigmoid
init_limit: 28.0
