# TensorBoard events, evaluation and checkpoints under the run's output folder.
eval_every: 10
eval_jobs: 2   # processes for the validation episodes
checkpoint_every: 5
progress: true
backend: tensorboard   # or wandb, mlflow, csv (torchrl's logger classes; wandb/mlflow if installed)
csv: true              # every scalar also in RUN/csv/scalars/
