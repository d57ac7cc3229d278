"""Run logging through torchrl's logger classes: TensorBoard (default), W&B or MLflow, plus CSV.

``logger.backend`` picks the main logger; ``logger.csv`` adds torchrl's CSV logger beside
it (``RUN/csv/scalars/<group>/<name>.csv``, one ``step,value`` line per record). Scalar
names are the same everywhere (``charts/…``, ``losses/…``, ``timing/…``, ``eval/…``).
"""

from __future__ import annotations

from pathlib import Path

from dvs_rg.config.schemas import BACKENDS, check_backend  # noqa: F401 (BACKENDS: re-exported)


def _make(backend: str, out: Path, name: str):
    from torchrl.record.loggers import CSVLogger, MLFlowLogger, TensorboardLogger, WandbLogger

    if backend == "tensorboard":
        return TensorboardLogger(exp_name="tensorboard", log_dir=str(out))
    if backend == "csv":
        return CSVLogger(exp_name="csv", log_dir=str(out))
    if backend == "wandb":
        return WandbLogger(exp_name=name, save_dir=str(out), project="dvs-rg", id=name, resume="allow")
    return MLFlowLogger(exp_name="dvs-rg", tracking_uri=(out / "mlruns").resolve().as_uri(), run_name=name)


class RunLogger:
    """The run's loggers behind one surface: ``scalar``, ``hparams``, ``close``."""

    def __init__(self, out: Path, backend: str = "tensorboard", csv: bool = True, name: str = "run") -> None:
        check_backend(backend)
        self.backend = backend
        self.loggers = {backend: _make(backend, Path(out), name)}
        if csv and backend != "csv":
            self.loggers["csv"] = _make("csv", Path(out), name)

    def scalar(self, name: str, value: float, step: int) -> None:
        for logger in self.loggers.values():
            logger.log_scalar(name, float(value), step=step)

    def hparams(self, values: dict, metrics: dict[str, float]) -> None:
        """The run's flat config and final figures. On TensorBoard they go into the run's
        own event file (``add_hparams`` would open a second run beside it)."""
        for backend, logger in self.loggers.items():
            if backend == "tensorboard":
                from torch.utils.tensorboard.summary import hparams

                writer = logger.experiment
                for summary in hparams(values, metrics):
                    writer.file_writer.add_summary(summary)
                for key, value in metrics.items():
                    writer.add_scalar(key, value)
                writer.flush()
            else:
                logger.log_hparams({**values, **metrics})

    def close(self) -> None:
        for backend, logger in self.loggers.items():
            if backend == "tensorboard":
                logger.experiment.close()
            elif backend == "csv":
                for f in logger.experiment.files.values():
                    f.close()
            elif backend == "wandb":
                logger.experiment.finish()
            elif backend == "mlflow":
                import mlflow

                mlflow.end_run()
