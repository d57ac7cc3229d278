"""Run folders under Hydra: a resume goes on in the run's own folder (``hydra.run.dir`` and
``hydra.output_subdir`` resolve from ``resume=``, conf/config.yaml), and a refused or
relocated job leaves no folder behind."""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

from omegaconf import OmegaConf

#: ``[dvs_rg] ...`` lines: on the console and in the run's train.log (conf/config.yaml).
log = logging.getLogger("dvs_rg")


def say(message: str) -> None:
    """``[dvs_rg] message`` on the console, and in train.log under Hydra."""
    if log.isEnabledFor(logging.INFO) and log.hasHandlers():
        log.info(message)
    else:
        print(f"[dvs_rg] {message}", flush=True)


def iterations(n: int) -> str:
    """``1 iteration``, ``2 iterations``."""
    return f"{n} iteration" + "s" * (n != 1)


def hydra_output_dir() -> Path | None:
    """The folder Hydra made for this job (``hydra.runtime.output_dir``); None without Hydra."""
    try:
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except Exception:  # not under @hydra.main (compose, a test): no folder of Hydra's
        return None


def remove_if_empty(folder: Path | None) -> None:
    """Remove ``folder`` if it holds nothing but what Hydra writes before a job runs
    (``.hydra/``, ``train.log``), and then its parents that this left empty below
    ``outputs/`` (``outputs/rg/seed-1/``, ``outputs/``): a refused or relocated job leaves
    no folder."""
    if folder is None or not folder.is_dir() or folder in (Path.cwd(), *Path.cwd().parents):
        return
    if not {p.name for p in folder.iterdir()} <= {".hydra", "train.log"}:
        return
    shutil.rmtree(folder)
    root = (Path.cwd() / "outputs").absolute()
    parent = folder.absolute().parent
    while (parent == root or root in parent.parents) and not any(parent.iterdir()):
        parent.rmdir()
        parent = parent.parent


def adopt_hydra_output(out_dir: Path) -> None:
    """A run that goes on in ``out_dir`` while Hydra made another folder for the job (a
    resume given ``hydra.run.dir``): train.log moves to ``out_dir`` and Hydra's folder goes."""
    made = hydra_output_dir()
    if made is None or made.absolute() == out_dir.absolute():
        return
    root = logging.getLogger()
    for handler in list(root.handlers):
        if isinstance(handler, logging.FileHandler) and Path(handler.baseFilename).parent == made.absolute():
            moved = logging.FileHandler(out_dir / Path(handler.baseFilename).name, delay=True)
            moved.setFormatter(handler.formatter)
            moved.setLevel(handler.level)
            root.removeHandler(handler)
            handler.close()
            root.addHandler(moved)
    remove_if_empty(made)


def resume_folder(resume: str | None) -> Path | None:
    """The run folder that ``resume=PATH`` names (PATH or the folder of its file), if it
    holds a checkpoint.pt; None for no resume, ``auto`` or anything else."""
    if not resume or resume == "auto":
        return None
    path = Path(resume)
    folder = path if path.is_dir() else path.parent
    return folder if (folder / "checkpoint.pt").is_file() else None


def hydra_run_dir(resume: str | None, default: str) -> str:
    """``hydra.run.dir``: a resumed run's own folder, else ``default`` (conf/config.yaml)."""
    folder = resume_folder(resume)
    return default if folder is None else str(folder)


def hydra_output_subdir(resume: str | None, output_dir: str) -> str | None:
    """``hydra.output_subdir``: none when resuming in a folder that holds a checkpoint, so
    that a resume keeps the run's ``.hydra/`` as it was; else ``.hydra``."""
    return None if resume and (Path(output_dir) / "checkpoint.pt").is_file() else ".hydra"


OmegaConf.register_new_resolver("dvs_rg.run_dir", hydra_run_dir, replace=True)
OmegaConf.register_new_resolver("dvs_rg.output_subdir", hydra_output_subdir, replace=True)
