# TensorBoard events, evaluation and checkpoints under the run's output folder:
# LoggerConfig's defaults (dvs_rg/config/schemas.py): validation every 10 iterations on 2
# processes, a checkpoint every 5, every scalar also in RUN/csv/scalars/. Other backends:
# logger.backend=wandb|mlflow|csv (torchrl's logger classes; wandb/mlflow if installed).
