# TensorBoard events, evaluation and checkpoints under the run's output folder.
eval_every: 10
eval_jobs: 2   # processes for the validation episodes
checkpoint_every: 5
progress: true
