# TensorBoard events, evaluation and checkpoints under the run's output folder.
eval_every: 10
checkpoint_every: 5
progress: true
